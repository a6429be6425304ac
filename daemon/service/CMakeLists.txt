# service: the daemon object (start-up, signals, reload) and systemd notification.
polar_layer_library(service SOURCES daemon.cpp feature_errors.cpp software_trigger.cpp systemd_notifier.cpp LIBS PkgConfig::SYSTEMD)
