cmake_minimum_required(VERSION 3.25)
project(polard VERSION 0.1.0 DESCRIPTION "Polarization camera streaming daemon" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# RelWithDebInfo defaults to -O2; the demosaic loops want -O3's vectoriser.
string(REPLACE "-O2" "-O3" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")

option(POLAR_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(POLAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # With clang (scripts/test.sh's choice: it builds this tree in about half gcc's time), line
  # tables are all a sanitizer's stack trace needs; after the build type's -g, so it wins.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_compile_options(-gline-tables-only)
  endif()
endif()

set(POLAR_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Shared reference data (models, golden outputs) read in place by tests")

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(Dependencies)
include(PolarTarget)
include(PolarFuzz)
include(PolarLayers)
include(GoogleTest)
enable_testing()

# Install locations: polard finds its installed default model by them (daemon/).
include(GNUInstallDirs)

add_subdirectory(proto)
add_subdirectory(daemon)
add_subdirectory(scene)
add_subdirectory(client)
add_subdirectory(tests)
add_subdirectory(bench)
add_subdirectory(training)
if(POLAR_FUZZ)
  add_subdirectory(fuzz)
endif()
# A layer that links a layer not below it is a configure error (cmake/PolarLayers.cmake).
polar_check_layer_links()

# Installation: binaries, the systemd unit (ExecStart pointing at the installed polard),
# the udev rule example and the config example.
install(TARGETS polard polarctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(POLARD_BINARY ${CMAKE_INSTALL_FULL_BINDIR}/polard)
configure_file(systemd/polard@.service ${PROJECT_BINARY_DIR}/systemd/polard@.service @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/systemd/polard@.service DESTINATION lib/systemd/system)
install(FILES systemd/90-polard-usb3vision.rules DESTINATION ${CMAKE_INSTALL_DATADIR}/polard)
install(FILES models/pfadn-default.pfadn models/README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/polard/models)
install(FILES config/polard.conf.example README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
