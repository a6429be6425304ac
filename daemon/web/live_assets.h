#pragma once
// The live page's files (daemon/web/assets/: index.html, live.js, live.css), compiled into
// polard as a GResource by glib-compile-resources at build time (daemon/web/CMakeLists.txt),
// so that polard serves them with nothing installed beside it.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <glib.h>

namespace polar::web {

struct BytesUnref {
  void operator()(GBytes *b) const { g_bytes_unref(b); }
};
using BytesPtr = std::unique_ptr<GBytes, BytesUnref>;

struct LiveAsset {
  BytesPtr bytes;           // the file as compiled in (static data, never copied)
  const char *content_type; // "text/html; charset=utf-8", ...
};

// The names served under /assets/.
const std::vector<std::string> &live_asset_names();
// One of them; null bytes for any other name.
LiveAsset live_asset(std::string_view name);
// The page served at "/": index.html with live.css and live.js put inline, so that loading
// it needs no further request (a page opened with ?token= could not pass the token to a
// <link> or <script> it names) and shows the same bytes as /assets/.
std::string live_page();

} // namespace polar::web
