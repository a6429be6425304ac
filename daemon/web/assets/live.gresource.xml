<?xml version="1.0" encoding="UTF-8"?>
<!-- The live page's files, compiled into polard (daemon/web/CMakeLists.txt; web/live_assets.h). -->
<gresources>
  <gresource prefix="/org/polard/web">
    <file>index.html</file>
    <file>live.js</file>
    <file>live.css</file>
  </gresource>
</gresources>
