# security: CURVE key files, the authorised keys and their roles, polard's ZAP handler,
# and the [security] files of a config loaded and checked (docs/security.md).
# libzmq through cppzmq's imported target, as the publish layer (see its CMakeLists.txt).
polar_layer_library(security
  SOURCES
    authorized_keys.cpp
    curve_keys.cpp
    denial_log.cpp
    security_files.cpp
    socket_events.cpp
    zap_authenticator.cpp
  LIBS cppzmq)
