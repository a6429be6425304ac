# polar-fake-camera: a GigE Vision polarization camera on loopback (Aravis ArvGvFakeCamera)
# rendering the synthetic scenes. Lands in ${PROJECT_BINARY_DIR}/tests (docs/architecture.md).

# The GenICam XML is embedded in the binary (a raw string literal), so it runs from any
# directory; configure_file re-runs when the XML changes.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/polar-fake-camera.xml POLAR_FAKE_CAMERA_XML)
string(FIND "${POLAR_FAKE_CAMERA_XML}" ")pfc_genicam\"" POLAR_FAKE_CAMERA_XML_CLASH)
if(NOT POLAR_FAKE_CAMERA_XML_CLASH EQUAL -1)
  message(FATAL_ERROR "polar-fake-camera.xml contains the raw string delimiter )pfc_genicam\"")
endif()
configure_file(genicam_xml.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/genicam_xml.h @ONLY)

add_executable(polar-fake-camera
  fake_camera_main.cpp
  fake_camera.cpp
  fake_camera_options.cpp
  frame_renderer.cpp
  ptp_clock.cpp
  recording_replay.cpp
  trigger_line.cpp
  trigger_scheduler.cpp)
polar_strict(polar-fake-camera)
target_include_directories(polar-fake-camera PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(polar-fake-camera PRIVATE polar_scene polar_recording PkgConfig::ARAVIS PkgConfig::GLIB PkgConfig::GOBJECT)
set_target_properties(polar-fake-camera PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
