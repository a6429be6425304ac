file(GLOB POLARCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(POLARCTL_SOURCES)
  add_executable(polarctl ${POLARCTL_SOURCES})
  polar_strict(polarctl)
  target_link_libraries(polarctl PRIVATE polar_core)
endif()

# The Python subscriber module and viewer (client/python) against a real polard and fake
# camera: Debian's /usr/bin/python3 (python3-zmq, -protobuf, -numpy, -opencv); skip code 77
# when a module or binary is missing. One fake camera per 127.0.0.1:3956: RESOURCE_LOCK.
find_program(POLAR_CLIENT_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(POLAR_CLIENT_PYTHON)
  add_test(NAME client.python_subscriber
           COMMAND ${POLAR_CLIENT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/tests/test_polar_subscriber.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(client.python_subscriber PROPERTIES
    LABELS integration RESOURCE_LOCK gvcp_loopback SKIP_RETURN_CODE 77 TIMEOUT 300
    ENVIRONMENT "POLAR_BUILD_DIR=${PROJECT_BINARY_DIR};POLAR_PROTO_PYTHON_DIR=${PROJECT_BINARY_DIR}/proto/python;PYTHONDONTWRITEBYTECODE=1")
endif()
