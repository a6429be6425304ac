#include "web/request_arguments.h"

#include <charconv>
#include <optional>

#include <glib.h>

namespace polar::web {
namespace {

// Decimal digits only, all of it (from_chars alone would take "-0").
std::optional<long> parse_coordinate(const std::string &text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  long v = 0;
  const char *end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || p != end)
    return std::nullopt;
  return v;
}

} // namespace

Result<Query> decode_query(const char *query) {
  Query out;
  if (!query || !*query)
    return out;
  GUriParamsIter it;
  g_uri_params_iter_init(&it, query, -1, "&", G_URI_PARAMS_WWW_FORM);
  for (;;) {
    char *key = nullptr, *value = nullptr;
    GError *error = nullptr;
    if (!g_uri_params_iter_next(&it, &key, &value, &error)) {
      std::string message = error ? std::string("bad query: ") + error->message : std::string();
      g_clear_error(&error);
      if (!message.empty())
        return Status::error(message);
      break;
    }
    std::string k = key ? key : "", v = value ? value : "";
    g_free(key);
    g_free(value);
    if (!out.emplace(k, v).second)
      return Status::error("bad query: '" + k + "' is given twice; each query key at most once");
  }
  return out;
}

Result<PixelArguments> pixel_arguments(const Query &query) {
  long xy[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const char *key = i == 0 ? "x" : "y";
    auto it = query.find(key);
    if (it == query.end())
      return Status::error(std::string("/api/pixel needs ") + key +
                           ": /api/pixel?x=COLUMN&y=ROW (full-resolution pixels)");
    auto v = parse_coordinate(it->second);
    if (!v)
      return Status::error(std::string(key) + " = '" + it->second + "' is not a pixel: a whole number from 0");
    xy[i] = *v;
  }
  for (const auto &[k, v] : query)
    if (k != "x" && k != "y")
      return Status::error("/api/pixel takes x and y only, not '" + k + "'");
  return PixelArguments{xy[0], xy[1]};
}

Result<views::View> stream_arguments(const Query &query) {
  views::View view = views::View::Composite;
  for (const auto &[k, v] : query) {
    if (k != "view")
      return Status::error("/stream.mjpg takes view only, not '" + k + "'");
    auto parsed = views::parse_view(v);
    if (!parsed)
      return Status::error("view = '" + v + "' is not a view: composite, intensity, aolp or dolp");
    view = *parsed;
  }
  return view;
}

} // namespace polar::web
