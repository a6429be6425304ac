#pragma once
// How the parts of the web endpoint (the live view, /metrics, /healthz) hang their pages on
// the one server (web/web_server.h), which checks every request before a handler sees it.
#include <functional>
#include <string>

#include <libsoup/soup.h>

#include "web/http_counters.h"
#include "web/request_arguments.h"

namespace polar::web {

// Runs on the web thread ("polar-http"). It must not block: long work goes to another
// thread with the message paused (soup_server_message_pause()) and is finished on the web
// thread through run_on_web_thread() (soup_server_message_unpause()).
using Handler = std::function<void(SoupServerMessage *message, const std::string &path, const Query &query)>;

class WebRoutes {
public:
  virtual ~WebRoutes() = default;
  // A handler for one exact path ("/metrics"), or for every path under a prefix when `path`
  // ends with '/' ("/assets/"). Before it runs, the server has answered by itself: a method
  // other than GET or HEAD (405), a missing or wrong token (401), a bad query (400), and
  // counted the request. The token may come as "Authorization: Bearer T" or as ?token=T
  // (what the page's own URLs carry); handlers never see the `token` query key.
  virtual void add(const std::string &path, Handler handler) = 0;
  // Queues fn to run on the web thread; callable from any thread, also after stop() began
  // (then fn is dropped without running).
  virtual void run_on_web_thread(std::function<void()> fn) = 0;
  // The web thread's GMainContext (sources a part attaches, e.g. timers, go here).
  virtual GMainContext *context() = 0;
  virtual HttpCounters &counters() = 0;
};

} // namespace polar::web
