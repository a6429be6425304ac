# Unit tests: one executable per tests/unit/*_test.cpp (label "unit", also run under
# ASan+UBSan by scripts/test.sh). Integration tests start real processes (label "integration").
file(GLOB POLAR_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
foreach(t ${POLAR_UNIT_TESTS})
  polar_add_gtest(${t} LABEL unit LIBS polar_core polar_scene)
endforeach()

file(GLOB POLAR_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*_test.cpp)
foreach(t ${POLAR_INTEGRATION_TESTS})
  polar_add_gtest(${t} LABEL integration LIBS polar_core polar_scene)
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fake-camera/CMakeLists.txt)
  add_subdirectory(fake-camera)
endif()
