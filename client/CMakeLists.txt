# polar_client: everything polarctl is made of but its main(), so the pieces have unit
# tests (tests/unit/client). A glob for now; explicit lists come with the layered build.
file(GLOB POLAR_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER POLAR_CLIENT_SOURCES EXCLUDE REGEX "/polarctl_main\\.cpp$")
add_library(polar_client STATIC ${POLAR_CLIENT_SOURCES})
polar_strict(polar_client)
target_include_directories(polar_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(polar_client PUBLIC polar_core)

add_executable(polarctl polarctl_main.cpp)
polar_strict(polarctl)
target_link_libraries(polarctl PRIVATE polar_client)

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
