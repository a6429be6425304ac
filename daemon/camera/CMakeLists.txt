# camera: Aravis devices and streams, features, the reconnect supervisor and its queue.
polar_layer_library(camera
  SOURCES
    aravis_camera.cpp
    camera_features.cpp
    camera_log.cpp
    camera_state.cpp
    camera_supervisor.cpp
    drop_counters.cpp
    feature_requests.cpp
    frame_queue.cpp
    reconnect_backoff.cpp
  LIBS PkgConfig::ARAVIS PkgConfig::GLIB PkgConfig::GOBJECT polar_proto)
