# The training pipeline's Python tests (label "python"), one CTest test per module, run
# by Debian's /usr/bin/python3 (the only interpreter that sees python3-torch). They use
# the polarctl built here for engine agreement and read ../shared in place.
find_program(POLAR_SYSTEM_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT POLAR_SYSTEM_PYTHON)
  message(STATUS "training tests: /usr/bin/python3 not found; not registered")
  return()
endif()
foreach(module network_semantics model_file synthetic loss training engine_agreement default_model recorded
               lcd_board lcd_truth lcd_evaluate lcd_acquire lcd_chain)
  add_test(NAME training.${module}
           COMMAND ${POLAR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_module.py ${module}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(training.${module} PROPERTIES
    LABELS python SKIP_RETURN_CODE 77 TIMEOUT 600
    ENVIRONMENT "POLAR_BUILD_DIR=${PROJECT_BINARY_DIR};POLAR_SHARED_DIR=${POLAR_SHARED_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
# The LCD acquisition tests start polard and the fake camera: in a private network namespace
# when they can (root), else on the shared loopback, which CTest must then not give to another
# camera test at the same time.
set_tests_properties(training.lcd_acquire training.lcd_chain PROPERTIES RESOURCE_LOCK gvcp_loopback)
