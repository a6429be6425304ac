# core: images, pixel formats, mosaic phase, Stokes of a pixel, image files, quality
# metrics, thread pool, log, status, clock. Uses no other layer.
polar_layer_library(core
  SOURCES
    clock.cpp
    log.cpp
    image_header.cpp
    input_file.cpp
    mosaic_io.cpp
    mosaic_phase.cpp
    sensor_codes.cpp
    pixel_format.cpp
    staged_files.cpp
    quality_metrics.cpp
    stokes.cpp
    thread_pool.cpp
  LIBS opencv_core opencv_imgcodecs Threads::Threads)
# Every layer includes its headers as "<layer>/<file>.h" from daemon/.
target_include_directories(polar_core PUBLIC ${PROJECT_SOURCE_DIR}/daemon)
target_compile_definitions(polar_core PUBLIC POLAR_VERSION="${PROJECT_VERSION}")
