# web: polard's HTTP endpoint ([http]; docs/web.md) — the live view, /metrics, /healthz.
polar_layer_library(web
  SOURCES
    access_policy.cpp
    health.cpp
    live_view.cpp
    metrics_text.cpp
    view_tap.cpp
    web_server.cpp
  LIBS PkgConfig::SOUP PkgConfig::GIO PkgConfig::GLIB PkgConfig::GOBJECT Threads::Threads)
