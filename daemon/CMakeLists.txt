# polar_core: everything the daemon is made of. polard, polarctl, tests and benchmarks link it.
file(GLOB_RECURSE POLAR_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/demosaic/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/camera/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/publish/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/control/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/config/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/service/*.cpp)
# Each SIMD tier is compiled from its own sources with its own flags (never -march=native);
# the dispatch table picks one at run time.
list(FILTER POLAR_CORE_SOURCES EXCLUDE REGEX "/kernels/(avx2|avx512)/")
file(GLOB POLAR_AVX2_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx2/*.cpp)
file(GLOB POLAR_AVX512_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kernels/avx512/*.cpp)

add_library(polar_core STATIC ${POLAR_CORE_SOURCES} ${POLAR_AVX2_SOURCES} ${POLAR_AVX512_SOURCES})
set_source_files_properties(${POLAR_AVX2_SOURCES} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mf16c")
set_source_files_properties(${POLAR_AVX512_SOURCES} PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mf16c")
polar_strict(polar_core)
target_include_directories(polar_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(polar_core PUBLIC POLAR_VERSION="${PROJECT_VERSION}"
  POLAR_DEFAULT_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
# Where `cmake --install` puts the default model (top-level CMakeLists.txt).
set_source_files_properties(demosaic/demosaic_factory.cpp PROPERTIES
  COMPILE_DEFINITIONS POLAR_INSTALLED_MODEL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/polard/models")
# libzmq comes through cppzmq's own imported target (plain include directory), not
# PkgConfig::ZMQ: libzmq.pc's "-isystem /usr/include/mit-krb5" landed in the include
# directories on the first configure and in the compile options on every later one, so
# the first re-configure of a build tree recompiled everything.
target_link_libraries(polar_core PUBLIC
  polar_proto opencv_core opencv_imgproc opencv_imgcodecs Eigen3::Eigen
  PkgConfig::ARAVIS PkgConfig::GLIB PkgConfig::GOBJECT cppzmq
  PkgConfig::SYSTEMD hdf5::hdf5 Threads::Threads)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(polard main.cpp)
  polar_strict(polard)
  target_link_libraries(polard PRIVATE polar_core)
endif()
