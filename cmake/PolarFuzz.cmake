# POLAR_FUZZ=ON: a libFuzzer build (docs/fuzzing.md). Everything is compiled with
# coverage instrumentation for libFuzzer plus AddressSanitizer and UBSan, so the layer
# libraries a target links are instrumented too; fuzz/ adds the targets
# (polar_fuzz_target). Only clang has libFuzzer: another compiler, or a clang whose
# libFuzzer runtime is missing, is a configure error that says what to install.
option(POLAR_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; use a separate build tree)" OFF)
if(NOT POLAR_FUZZ)
  return()
endif()

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "POLAR_FUZZ=ON needs clang for C and C++ (libFuzzer); got ${CMAKE_C_COMPILER_ID}/"
                      "${CMAKE_CXX_COMPILER_ID}. Configure a separate tree with -DCMAKE_C_COMPILER=clang "
                      "-DCMAKE_CXX_COMPILER=clang++ (Debian: apt-get install clang libclang-rt-14-dev)")
endif()
if(POLAR_SANITIZE)
  message(FATAL_ERROR "POLAR_FUZZ=ON already builds with ASan+UBSan; leave POLAR_SANITIZE off")
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer,address,undefined")
check_cxx_source_compiles([[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *, std::size_t) { return 0; }
]] POLAR_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT POLAR_HAVE_LIBFUZZER)
  message(FATAL_ERROR "POLAR_FUZZ=ON: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer "
                      "(Debian: apt-get install libclang-rt-14-dev); see CMakeFiles/CMakeError.log")
endif()

# fuzzer-no-link: coverage counters everywhere, libFuzzer's main only in the targets.
# -fno-sanitize-recover: a UBSan finding is a crash the fuzzer stops on and saves.
# -gline-tables-only (after the build type's -g, so it wins): stack traces keep file and
# line, and the objects are smaller (the build is about as fast).
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                    -fno-omit-frame-pointer -gline-tables-only)
add_link_options(-fsanitize=address,undefined)

# polar_fuzz_target(NAME SOURCES file... [LIBS target...])
# A libFuzzer executable fuzz/<NAME> (its entry point LLVMFuzzerTestOneInput in SOURCES),
# built with the project's warnings, linked to LIBS; its seed corpus is
# fuzz/corpus/<NAME>/ and its dictionary, if any, fuzz/dict/<NAME>.dict (scripts/test.sh
# and docs/fuzzing.md run it with both). The target joins `polar_fuzz`, which builds them all.
function(polar_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "polar_fuzz_target(${name}): SOURCES is required")
  endif()
  if(NOT IS_DIRECTORY ${PROJECT_SOURCE_DIR}/fuzz/corpus/${name})
    message(FATAL_ERROR "polar_fuzz_target(${name}): no seed corpus fuzz/corpus/${name}/ (docs/fuzzing.md)")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  polar_strict(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(polar_fuzz ${name})
  set_property(GLOBAL APPEND PROPERTY POLAR_FUZZ_TARGETS ${name})
endfunction()
