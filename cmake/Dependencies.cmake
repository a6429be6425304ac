# Every dependency comes from Debian 12; a missing one stops the configure step with
# the name of the package that provides it (scripts/bootstrap.sh installs them all).
find_package(PkgConfig)
if(NOT PkgConfig_FOUND)
  message(FATAL_ERROR "pkg-config not found: apt-get install pkg-config")
endif()

function(polar_require_pkgconfig target module debian_package)
  pkg_check_modules(${target} QUIET IMPORTED_TARGET GLOBAL ${module})
  if(NOT ${target}_FOUND)
    message(FATAL_ERROR "pkg-config module '${module}' not found: apt-get install ${debian_package}")
  endif()
  message(STATUS "Found ${module} ${${target}_VERSION}")
endfunction()

macro(polar_require_package name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "${name} ${ARGN} not found: apt-get install ${debian_package}")
  endif()
endmacro()

polar_require_pkgconfig(GLIB "glib-2.0>=2.74" libglib2.0-dev)
polar_require_pkgconfig(GOBJECT "gobject-2.0" libglib2.0-dev)
# aravis-0.8.pc lists libusb-1.0 as a private requirement, so it needs libusb-1.0-0-dev too.
polar_require_pkgconfig(USB "libusb-1.0" libusb-1.0-0-dev)
polar_require_pkgconfig(ARAVIS "aravis-0.8>=0.8.20" libaravis-dev)
polar_require_pkgconfig(ZMQ "libzmq>=4.3" libzmq3-dev)
polar_require_pkgconfig(SYSTEMD "libsystemd" libsystemd-dev)
# The web view, /metrics and /healthz (daemon/web/): libsoup 3's HTTP server; TLS through
# GIO (glib-networking, which libsoup-3.0-0 depends on).
polar_require_pkgconfig(SOUP "libsoup-3.0>=3.2" libsoup-3.0-dev)
polar_require_pkgconfig(GIO "gio-2.0" libglib2.0-dev)
# The snapshot download (/snapshot.zip): zip archives (daemon/views/zip_archive.h).
polar_require_pkgconfig(LIBARCHIVE "libarchive>=3.6" libarchive-dev)

polar_require_package(cppzmq cppzmq-dev)
polar_require_package(Eigen3 libeigen3-dev 3.4 NO_MODULE)
polar_require_package(OpenCV libopencv-dev 4.6 COMPONENTS core imgproc imgcodecs dnn)
polar_require_package(Protobuf "libprotobuf-dev protobuf-compiler" 3.21)
if(NOT Protobuf_PROTOC_EXECUTABLE)
  message(FATAL_ERROR "protoc not found: apt-get install protobuf-compiler")
endif()
polar_require_package(HDF5 libhdf5-dev COMPONENTS C)
# zlib: the recording layer compresses /mosaic chunks on several threads (HDF5's deflate format).
polar_require_package(ZLIB zlib1g-dev)
polar_require_package(GTest "libgtest-dev libgmock-dev")
polar_require_package(benchmark libbenchmark-dev)
find_package(Threads REQUIRED)
