# Synthetic polarization scenes with ground truth (tests, fake camera, demo, benchmarks).
# The daemon itself never links this.
file(GLOB POLAR_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER POLAR_SCENE_SOURCES EXCLUDE REGEX "/polar_synth_main\\.cpp$")
add_library(polar_scene STATIC ${POLAR_SCENE_SOURCES})
polar_strict(polar_scene)
target_include_directories(polar_scene PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(polar_scene PUBLIC polar_core)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/polar_synth_main.cpp)
  add_executable(polar-synth polar_synth_main.cpp)
  polar_strict(polar-synth)
  target_link_libraries(polar-synth PRIVATE polar_scene)
endif()
