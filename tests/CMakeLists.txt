# Unit tests: one executable per tests/unit/*_test.cpp (label "unit", also run under
# ASan+UBSan by scripts/test.sh). Integration tests start real processes (label "integration").
# Helpers shared by tests (child processes, temporary directories).
add_library(polar_test_support STATIC support/child_process.cpp support/live_daemon.cpp)
polar_strict(polar_test_support)
target_include_directories(polar_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(polar_test_support PRIVATE POLAR_BINARY_DIR="${PROJECT_BINARY_DIR}")

file(GLOB POLAR_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
foreach(t ${POLAR_UNIT_TESTS})
  polar_add_gtest(${t} LABEL unit LIBS polar_core polar_scene polar_test_support
                  $<$<STREQUAL:$<PATH:GET_PARENT_PATH,${t}>,${CMAKE_CURRENT_SOURCE_DIR}/unit/client>:polar_client>)
endforeach()

file(GLOB POLAR_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
foreach(t ${POLAR_INTEGRATION_TESTS})
  polar_add_gtest(${t} LABEL integration LIBS polar_core polar_scene polar_test_support)
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fake-camera/CMakeLists.txt)
  add_subdirectory(fake-camera)
endif()
