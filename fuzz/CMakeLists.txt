# libFuzzer targets (docs/fuzzing.md), built only with -DPOLAR_FUZZ=ON in a clang tree
# (cmake/PolarFuzz.cmake): `cmake --build build-fuzz --target polar_fuzz` builds them and
# only the layer libraries they link. One target per parser of outside input; each has a
# seed corpus in fuzz/corpus/<name>/ (scripts/test.sh runs every one found there).
add_custom_target(polar_fuzz)

# Control requests: a Request part's bytes -> the checks the control server runs.
polar_fuzz_target(control_request_fuzz SOURCES control_request_fuzz.cpp LIBS polar_control)
# Config files: key-file text -> parse_daemon_config (syntax, keys, values).
polar_fuzz_target(daemon_config_fuzz SOURCES daemon_config_fuzz.cpp LIBS polar_config)
# Model files: bytes -> parse_model (size, magic, version, protobuf, tensors, CRCs, validate).
polar_fuzz_target(model_file_fuzz SOURCES model_file_fuzz.cpp LIBS polar_demosaic)
# Mosaic image files: bytes -> header probe with the pixel cap -> decode -> mosaic checks.
polar_fuzz_target(mosaic_file_fuzz SOURCES mosaic_file_fuzz.cpp LIBS polar_core)
# Camera worker messages: datagrams from the (hostile) worker -> decode_worker_message + FrameAcceptor.
polar_fuzz_target(camera_worker_message_fuzz SOURCES camera_worker_message_fuzz.cpp LIBS polar_camera)
# Security inputs: byte 0 picks an authorised keys file (parse_authorized_keys: roles, Z85
# keys, names, duplicates) or a CURVE key file (parse_certificate: zcert text, key pairs).
polar_fuzz_target(authorized_keys_fuzz SOURCES authorized_keys_fuzz.cpp LIBS polar_security)
polar_fuzz_target(lcd_screen_file_fuzz SOURCES lcd_screen_file_fuzz.cpp LIBS polar_scene)
# Web requests: an Authorization header and a URL's query -> bearer_token, decode_query and
# the /api/pixel and /stream.mjpg arguments. The two web sources are compiled in rather than
# the web layer linked, which would build the whole pipeline in the fuzz tree.
polar_fuzz_target(web_query_fuzz
  SOURCES web_query_fuzz.cpp ${PROJECT_SOURCE_DIR}/daemon/web/access_policy.cpp
          ${PROJECT_SOURCE_DIR}/daemon/web/request_arguments.cpp
  LIBS polar_views polar_config PkgConfig::GIO PkgConfig::GLIB)
