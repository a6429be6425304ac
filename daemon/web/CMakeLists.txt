# web: polard's HTTP endpoint ([http]; docs/web.md) — the live view, /metrics, /healthz.
polar_layer_library(web
  SOURCES
    access_policy.cpp
    health.cpp
    live_assets.cpp
    live_view.cpp
    metrics_text.cpp
    request_arguments.cpp
    view_tap.cpp
    viewer_pacer.cpp
    web_server.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/live_assets_resource.c
  LIBS PkgConfig::SOUP PkgConfig::GIO PkgConfig::GLIB PkgConfig::GOBJECT Threads::Threads)

# The live page's files (assets/) compiled in as a GResource (web/live_assets.h), rebuilt
# when any of them changes.
find_program(GLIB_COMPILE_RESOURCES glib-compile-resources REQUIRED)
set(POLAR_WEB_ASSETS assets/index.html assets/live.js assets/live.css)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/live_assets_resource.c
  COMMAND ${GLIB_COMPILE_RESOURCES} --generate-source --c-name polar_web_assets
          --sourcedir=${CMAKE_CURRENT_SOURCE_DIR}/assets
          --target=${CMAKE_CURRENT_BINARY_DIR}/live_assets_resource.c
          ${CMAKE_CURRENT_SOURCE_DIR}/assets/live.gresource.xml
  DEPENDS assets/live.gresource.xml ${POLAR_WEB_ASSETS}
  COMMENT "Compiling the live page's assets into a GResource"
  VERBATIM)
