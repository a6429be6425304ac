# The daemon's layers, lowest first (cmake/PolarLayers.cmake, docs/architecture.md): one
# folder, one library polar_<layer>, linked only to the layers below it.
add_subdirectory(core)
add_subdirectory(kernels)
add_subdirectory(recording)
add_subdirectory(demosaic)
add_subdirectory(model_import)
add_subdirectory(config)
add_subdirectory(camera)
add_subdirectory(security)
add_subdirectory(publish)
add_subdirectory(control)
add_subdirectory(pipeline)
add_subdirectory(service)

add_executable(polard main.cpp)
polar_strict(polard)
target_link_libraries(polard PRIVATE polar_service)
