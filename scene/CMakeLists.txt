# scene: synthetic polarization scenes with ground truth (tests, fake camera, demo,
# benchmarks). The daemon itself never links it.
polar_layer_library(scene
  SOURCES
    dead_leaves.cpp
    lcd_homography.cpp
    lcd_scene.cpp
    lcd_screen_file.cpp
    lcd_screen_link.cpp
    lcd_settings.cpp
    ramp_scene.cpp
    render.cpp
    scene.cpp
    sensor_region.cpp
    spheres_scene.cpp
    texture_scene.cpp
    value_noise.cpp
  LIBS opencv_core opencv_imgcodecs opencv_imgproc)
target_include_directories(polar_scene PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(polar-synth polar_synth_main.cpp)
polar_strict(polar-synth)
target_link_libraries(polar-synth PRIVATE polar_scene)
