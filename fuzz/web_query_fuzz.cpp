// The web endpoint's own parsing of a request (docs/web.md): everything polard reads from
// a URL or a header itself, after libsoup has parsed the HTTP. The input is an
// "Authorization" header value, a newline, and the query string of a URL.
//  - The header through bearer_token(): a token found is part of the header, without blanks
//    around it, after a case-insensitive "Bearer" and a blank; equal_in_constant_time()
//    agrees with ==.
//  - The query through decode_query() (web/request_arguments.h): a refusal says "bad query:";
//    an accepted query, escaped again key by key, decodes to the same keys and values.
//  - The decoded query through pixel_arguments() and stream_arguments(), as /api/pixel and
//    /stream.mjpg take it: accepted arguments are what the keys say (x and y digits only;
//    the view's name), and a refusal names a key of the query or the one missing.
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <glib.h>

#include "web/access_policy.h"
#include "web/request_arguments.h"

namespace {

using namespace polar;
using namespace polar::web;

void require(bool condition) {
  if (!condition)
    std::abort();
}

void check_authorization(const std::string &header) {
  auto token = bearer_token(header);
  require(equal_in_constant_time(header, header));
  if (!token)
    return;
  require(token->data() >= header.data() && token->data() + token->size() <= header.data() + header.size());
  if (!token->empty())
    require(token->front() != ' ' && token->front() != '\t' && token->back() != ' ' && token->back() != '\t');
  const std::string_view before(header.data(), std::size_t(token->data() - header.data()));
  require(before.find_first_not_of(" \t") != std::string_view::npos);
  const std::string_view scheme = before.substr(before.find_first_not_of(" \t"), 6);
  require(g_ascii_strncasecmp(std::string(scheme).c_str(), "bearer", 6) == 0);
  const std::string copy(*token);
  require(equal_in_constant_time(copy, *token));
  require(equal_in_constant_time(copy + "x", *token) == false);
  if (!copy.empty())
    require(!equal_in_constant_time(copy.substr(1), *token));
}

std::string escape(const std::string &s) {
  char *e = g_uri_escape_string(s.c_str(), nullptr, FALSE);
  std::string out(e);
  g_free(e);
  return out;
}

bool digits(const std::string &s) {
  if (s.empty())
    return false;
  for (char ch : s)
    if (!std::isdigit(static_cast<unsigned char>(ch)))
      return false;
  return true;
}

void check_query(const std::string &text) {
  auto query = decode_query(text.c_str());
  if (!query.ok()) {
    require(query.message().rfind("bad query: ", 0) == 0);
    return;
  }
  // The server hands decode_query() a C string, as here. A decoded NUL (%00, if GLib lets
  // one through) cannot be escaped back from a C string, so such a query is not re-read.
  std::string again;
  bool plain = true;
  for (const auto &[k, v] : *query) {
    plain &= k.find('\0') == std::string::npos && v.find('\0') == std::string::npos;
    again += (again.empty() ? "" : "&") + escape(k) + "=" + escape(v);
  }
  if (plain) {
    auto reread = decode_query(again.c_str());
    require(reread.ok() && *reread == *query);
  }

  auto pixel = pixel_arguments(*query);
  if (pixel.ok()) {
    require(query->size() == 2 && digits(query->at("x")) && digits(query->at("y")));
    require(pixel->x >= 0 && pixel->y >= 0);
    require(std::stol(query->at("x")) == pixel->x && std::stol(query->at("y")) == pixel->y);
  } else {
    const std::string &m = pixel.message();
    bool named = m.find("needs x") != std::string::npos || m.find("needs y") != std::string::npos;
    for (const auto &[k, v] : *query)
      named |= m.find("'" + k + "'") != std::string::npos || m.find(k + " = '" + v + "'") != std::string::npos;
    require(named);
  }

  auto view = stream_arguments(*query);
  if (view.ok()) {
    require(query->size() <= 1);
    if (query->size() == 1)
      require(query->begin()->first == "view" && query->begin()->second == views::view_name(*view));
    else
      require(*view == views::View::Composite);
  } else {
    require(!query->empty());
    bool named = false;
    for (const auto &[k, v] : *query)
      named |= view.message().find("'" + k + "'") != std::string::npos ||
               view.message().find("view = '" + v + "'") != std::string::npos;
    require(named);
  }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::string input(reinterpret_cast<const char *>(data), size);
  const auto newline = input.find('\n');
  check_authorization(input.substr(0, newline));
  check_query(newline == std::string::npos ? std::string() : input.substr(newline + 1));
  return 0;
}
