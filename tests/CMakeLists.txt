# Unit tests: one executable per tests/unit/<layer>/**/*_test.cpp (label "unit", also run
# under ASan+UBSan by scripts/test.sh), linked to the library of the layer its folder
# names, so that a layer's tests build against that layer and the ones below it. Some
# folders need a layer above too: the kernel tests run the whole PFADN engine on each
# tier, with models imported from the authors' files; the demosaic tests score methods
# on synthetic scenes. Integration tests start real processes (label "integration").
# Helpers shared by tests (child processes, the live daemon fixture, test data).
add_library(polar_test_support STATIC support/child_process.cpp support/live_daemon.cpp support/private_network.cpp
            support/process_sockets.cpp)
polar_strict(polar_test_support)
target_include_directories(polar_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(polar_test_support PRIVATE POLAR_BINARY_DIR="${PROJECT_BINARY_DIR}")

set(POLAR_UNIT_LIBS_core polar_core)
set(POLAR_UNIT_LIBS_kernels polar_kernels polar_demosaic polar_model_import)
set(POLAR_UNIT_LIBS_demosaic polar_demosaic polar_model_import polar_scene)
set(POLAR_UNIT_LIBS_scene polar_scene)
set(POLAR_UNIT_LIBS_recording polar_recording)
set(POLAR_UNIT_LIBS_views polar_views)
set(POLAR_UNIT_LIBS_model_import polar_model_import)
set(POLAR_UNIT_LIBS_proto polar_proto)
set(POLAR_UNIT_LIBS_config polar_config)
set(POLAR_UNIT_LIBS_camera polar_camera)
set(POLAR_UNIT_LIBS_security polar_security)
set(POLAR_UNIT_LIBS_publish polar_publish)
set(POLAR_UNIT_LIBS_control polar_control)
set(POLAR_UNIT_LIBS_pipeline polar_pipeline)
set(POLAR_UNIT_LIBS_web polar_web)
set(POLAR_UNIT_LIBS_client polar_client)

file(GLOB_RECURSE POLAR_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
foreach(t ${POLAR_UNIT_TESTS})
  file(RELATIVE_PATH relative ${CMAKE_CURRENT_SOURCE_DIR}/unit ${t})
  string(REGEX MATCH "^[^/]+" folder "${relative}")
  if(NOT DEFINED POLAR_UNIT_LIBS_${folder} OR folder STREQUAL relative)
    message(FATAL_ERROR "tests/unit/${relative}: a unit test lives in the folder of the layer it tests "
                        "(tests/unit/<layer>/, one of the POLAR_UNIT_LIBS_* of tests/CMakeLists.txt)")
  endif()
  polar_add_gtest(${t} LABEL unit LIBS ${POLAR_UNIT_LIBS_${folder}} polar_test_support)
  get_filename_component(name ${t} NAME_WE)
  list(APPEND POLAR_UNIT_TEST_TARGETS ${name})
endforeach()
# What the unit tests need and nothing else (the sanitizer build of scripts/test.sh builds
# only this): the test programs, and the tool scene_test runs.
add_custom_target(polar_unit_tests)
add_dependencies(polar_unit_tests ${POLAR_UNIT_TEST_TARGETS} polar-synth)

file(GLOB POLAR_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
foreach(t ${POLAR_INTEGRATION_TESTS})
  polar_add_gtest(${t} LABEL integration LIBS polar_camera polar_model_import polar_scene polar_recording polar_test_support cppzmq
                  PkgConfig::SOUP)
endforeach()

# Fault injection (tests/faults/): hostile packets, clients and files against real processes,
# each test in a private network namespace of its own (skipped where none can be made), so
# they take no loopback lock.
file(GLOB POLAR_FAULT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/faults/*_test.cpp)
foreach(t ${POLAR_FAULT_TESTS})
  polar_add_gtest(${t} LABEL faults LIBS polar_camera polar_scene polar_test_support cppzmq)
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fake-camera/CMakeLists.txt)
  add_subdirectory(fake-camera)
endif()

# The live page in headless Chromium (label integration; python3 drives it over DevTools).
add_subdirectory(browser)

# Python tests of the outside interfaces against real processes (tests/python/).
add_subdirectory(python)

# The layering (cmake/PolarLayers.cmake, docs/architecture.md): no include crosses a layer
# upward; and the checks themselves catch an upward include and an upward link.
add_test(NAME architecture.layers
         COMMAND ${CMAKE_COMMAND} -DPOLAR_SOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
add_test(NAME architecture.layers_finds_upward_include
         COMMAND ${CMAKE_COMMAND} -DPOLAR_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/architecture/upward_include
                 -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
set_tests_properties(architecture.layers_finds_upward_include PROPERTIES
  PASS_REGULAR_EXPRESSION "daemon/kernels/upward.cpp:3: includes \"demosaic/demosaicer.h\""
  FAIL_REGULAR_EXPRESSION "image_stub|none upward")
add_test(NAME architecture.links_finds_upward_link
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/architecture/upward_link
                 -B ${CMAKE_CURRENT_BINARY_DIR}/architecture/upward_link -DPOLAR_CMAKE_DIR=${PROJECT_SOURCE_DIR}/cmake)
set_tests_properties(architecture.links_finds_upward_link PROPERTIES
  PASS_REGULAR_EXPRESSION "polar_kernels links polar_demosaic, which is not below it")
set_tests_properties(architecture.layers architecture.layers_finds_upward_include architecture.links_finds_upward_link
  PROPERTIES LABELS architecture)
