# config: the per-camera key-file config (GLib), parsed, validated and listed.
polar_layer_library(config SOURCES daemon_config.cpp LIBS PkgConfig::GLIB)
