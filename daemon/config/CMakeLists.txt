# config: the per-camera key-file config (GLib), parsed, validated and listed.
polar_layer_library(config SOURCES daemon_config.cpp config_checks.cpp LIBS PkgConfig::GLIB)
