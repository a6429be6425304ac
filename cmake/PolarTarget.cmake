# Our own targets build with warnings as errors; generated code (protobuf) does not.
# GCC 12 reports -Wrestrict false positives inside std::string at -O3 (GCC bug 105651),
# so that one warning is off. Under the sanitizers GCC's -Wmaybe-uninitialized reports
# false positives in libstdc++ headers (its manual says so for -fsanitize=address), so
# sanitizer builds keep it as a warning; the normal build still fails on it.
function(polar_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
    $<$<AND:$<CXX_COMPILER_ID:GNU>,$<BOOL:${POLAR_SANITIZE}>>:-Wno-error=maybe-uninitialized>)
endfunction()

# One gtest executable per *_test.cpp, its tests registered individually with ctest.
function(polar_add_gtest source)
  cmake_parse_arguments(ARG "" "LABEL" "LIBS" ${ARGN})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  polar_strict(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    POLAR_SHARED_DIR="${POLAR_SHARED_DIR}"
    POLAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    POLAR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Only one fake camera can serve GigE Vision control on 127.0.0.1 at a time, so tests
  # that start one (all integration tests may) never run concurrently.
  if(ARG_LABEL STREQUAL "integration")
    gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABEL}" RESOURCE_LOCK gvcp_loopback DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABEL}" DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
