# Wire schemas (polar.v1): compiled once into polar_proto, used by daemon, client and tests.
set(POLAR_PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/polar/v1/camera_worker.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/polar/v1/control.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/polar/v1/frame.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/polar/v1/model.proto)
add_library(polar_proto STATIC ${POLAR_PROTO_FILES})
protobuf_generate(TARGET polar_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(polar_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(polar_proto PUBLIC protobuf::libprotobuf)

# Python bindings for the subscriber module and tests (protoc --python_out).
set(POLAR_PY_OUT ${CMAKE_CURRENT_BINARY_DIR}/python)
file(MAKE_DIRECTORY ${POLAR_PY_OUT})
set(py_outputs "")
foreach(p ${POLAR_PROTO_FILES})
  get_filename_component(stem ${p} NAME_WE)
  list(APPEND py_outputs ${POLAR_PY_OUT}/polar/v1/${stem}_pb2.py)
endforeach()
add_custom_command(OUTPUT ${py_outputs}
  COMMAND ${Protobuf_PROTOC_EXECUTABLE} -I ${CMAKE_CURRENT_SOURCE_DIR} --python_out=${POLAR_PY_OUT} ${POLAR_PROTO_FILES}
  DEPENDS ${POLAR_PROTO_FILES} COMMENT "Generating Python protobuf modules")
add_custom_target(polar_proto_python ALL DEPENDS ${py_outputs})
