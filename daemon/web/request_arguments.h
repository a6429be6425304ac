#pragma once
// What a request's URL says, parsed before any handler acts on it (docs/web.md, "Access"
// and "The live page"): the query string, decoded by GLib, and the arguments of
// /api/pixel and /stream.mjpg. Every refusal is a message that names the key and the value
// and says what is accepted (the server answers it as 400). Pure: no I/O, no libsoup;
// fuzz/web_query_fuzz.cpp drives these with hostile URLs.
#include <map>
#include <string>

#include "core/status.h"
#include "views/view_pictures.h"

namespace polar::web {

using Query = std::map<std::string, std::string>; // decoded; a key given twice is a 400 before any handler

// The query after '?' (null or empty: none), '&'-separated, percent- and '+'-decoded as
// for forms (g_uri_params_iter). A key given twice, a key without '=' or a bad escape is
// an error naming it.
Result<Query> decode_query(const char *query);

// /api/pixel?x=COLUMN&y=ROW: full-resolution coordinates, whole numbers from 0 (the frame
// size is checked later, against the frame that answers). No other key is accepted.
struct PixelArguments {
  long x = 0, y = 0;
};
Result<PixelArguments> pixel_arguments(const Query &query);

// /stream.mjpg?view=NAME: which view (composite when absent). No other key is accepted.
Result<views::View> stream_arguments(const Query &query);

} // namespace polar::web
