# Python tests of polard's outside interfaces against real processes, run by Debian's
# /usr/bin/python3 (skip code 77 when a module or binary is missing; the reason is printed).
# One fake camera per 127.0.0.1:3956: RESOURCE_LOCK, as the integration tests.
find_program(POLAR_TESTS_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(POLAR_TESTS_PYTHON)
  # /metrics parsed by prometheus_client agrees with `polarctl status --json` (issue 18).
  add_test(NAME web.metrics_agreement
           COMMAND ${POLAR_TESTS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_metrics_agreement.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(web.metrics_agreement PROPERTIES
    LABELS integration RESOURCE_LOCK gvcp_loopback SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "POLAR_BUILD_DIR=${PROJECT_BINARY_DIR};POLAR_PROTO_PYTHON_DIR=${PROJECT_BINARY_DIR}/proto/python;PYTHONDONTWRITEBYTECODE=1")
endif()
