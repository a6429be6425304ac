# polar_client: everything polarctl is made of but its main(), so that the pieces have
# unit tests (tests/unit/client/).
polar_layer_library(client
  SOURCES
    batch_command.cpp
    batch_hdf5_guard.cpp
    batch_image_dir.cpp
    batch_progress.cpp
    batch_runner.cpp
    batch_sink.cpp
    batch_source.cpp
    camera_directory.cpp
    capture_manifest.cpp
    command_model.cpp
    config_summary.cpp
    control_client.cpp
    curve_client.cpp
    daemon_commands.cpp
    daemon_target.cpp
    demosaic_command.cpp
    demosaic_confidence.cpp
    endpoint_probe.cpp
    feature_commands.cpp
    feature_value.cpp
    frame_subscriber.cpp
    handshake_monitor.cpp
    handshake_probe.cpp
    info_command.cpp
    key_file_choice.cpp
    keygen_command.cpp
    monitor_command.cpp
    monitor_line.cpp
    option_parser.cpp
    publish_endpoint.cpp
    record_command.cpp
    record_hdf5.cpp
    record_on_daemon_command.cpp
    recorded_frame.cpp
    refusal_messages.cpp
    reload_command.cpp
    security_lines.cpp
    sequence_gaps.cpp
    snapshot_reply_files.cpp
    stop_signal.cpp
    synchronised_record.cpp
    synchronised_snapshot.cpp
    trigger_command.cpp
    trigger_options.cpp
    trigger_reply.cpp
    trigger_status_line.cpp
    trigger_time.cpp
  LIBS cppzmq opencv_core opencv_imgcodecs opencv_imgproc)
target_include_directories(polar_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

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
# CURVE in the Python clients (client/python/polar_curve.py) against pyzmq servers in the
# test's own process: no polard, no fake camera, no loopback lock.
if(POLAR_CLIENT_PYTHON)
  add_test(NAME client.python_curve
           COMMAND ${POLAR_CLIENT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/tests/test_polar_curve.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(client.python_curve PROPERTIES
    LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 120
    ENVIRONMENT "POLAR_BUILD_DIR=${PROJECT_BINARY_DIR};POLAR_PROTO_PYTHON_DIR=${PROJECT_BINARY_DIR}/proto/python;PYTHONDONTWRITEBYTECODE=1")
endif()
# polard.recording (client/python/polard/recording.py) on files written with h5py in the
# layout of recording/recording_file.h: no polard, no camera.
if(POLAR_CLIENT_PYTHON)
  add_test(NAME client.python_recording
           COMMAND ${POLAR_CLIENT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/tests/test_recording.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(client.python_recording PROPERTIES
    LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
# The package as users install it: pip install ./client/python (offline) into a fresh venv in a
# temporary folder, the README's two five-line scripts (one against polard + fake camera, one
# on a recording), console scripts, old file names, editable install.
if(POLAR_CLIENT_PYTHON)
  add_test(NAME client.python_package
           COMMAND ${POLAR_CLIENT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/tests/test_package.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(client.python_package PROPERTIES
    LABELS integration RESOURCE_LOCK gvcp_loopback SKIP_RETURN_CODE 77 TIMEOUT 600
    ENVIRONMENT "POLAR_BUILD_DIR=${PROJECT_BINARY_DIR};POLAR_PROTO_PYTHON_DIR=${PROJECT_BINARY_DIR}/proto/python;PYTHONDONTWRITEBYTECODE=1")
endif()
