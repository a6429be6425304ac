# Fixture of tests/architecture: a kernels library that links the demosaic library above
# it. Configuring this project must fail in polar_check_layer_links().
cmake_minimum_required(VERSION 3.25)
project(polar_upward_link LANGUAGES NONE)
include(${POLAR_CMAKE_DIR}/PolarLayers.cmake)
add_library(polar_core INTERFACE)
add_library(polar_kernels INTERFACE)
add_library(polar_demosaic INTERFACE)
target_link_libraries(polar_kernels INTERFACE polar_core polar_demosaic)
target_link_libraries(polar_demosaic INTERFACE polar_kernels)
polar_check_layer_links()
