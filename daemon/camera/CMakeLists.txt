# camera: Aravis devices and streams, features, the reconnect supervisor and its queue, the
# camera worker process and its validated hand-over.
polar_layer_library(camera
  SOURCES
    aravis_camera.cpp
    camera_features.cpp
    camera_log.cpp
    camera_runner.cpp
    camera_state.cpp
    camera_supervisor.cpp
    camera_worker.cpp
    device_clock_mapper.cpp
    drop_counters.cpp
    feature_requests.cpp
    feature_settings.cpp
    frame_ids.cpp
    frame_queue.cpp
    frame_ring.cpp
    frame_tap.cpp
    reconnect_backoff.cpp
    stream_socket_pin.cpp
    ptp_settings.cpp
    trigger_settings.cpp
    worker_capabilities.cpp
    worker_channel.cpp
    worker_host.cpp
    worker_messages.cpp
  LIBS PkgConfig::ARAVIS PkgConfig::GLIB PkgConfig::GOBJECT polar_proto)
