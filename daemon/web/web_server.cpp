#include "web/web_server.h"

#include <atomic>
#include <cstring>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include <pthread.h>

#include "core/log.h"
#include "publish/plane_encoding.h"
#include "web/access_policy.h"
#include "web/health.h"
#include "web/live_view.h"
#include "web/metrics_text.h"
#include "web/request_arguments.h"

namespace polar::web {
namespace {

struct MainContextUnref {
  void operator()(GMainContext *c) const { g_main_context_unref(c); }
};
struct MainLoopUnref {
  void operator()(GMainLoop *l) const { g_main_loop_unref(l); }
};

// Connections (requests being read, answered or streamed, and idle keep-alive ones) beyond
// the viewers: pages, assets, /api/status, scrapes. Beyond max_viewers + this, a request
// is answered 503 at once and its connection closed.
constexpr int kSpareConnections = 32;

// Where the early handler leaves the decoded query (without `token`) for the handler.
constexpr const char *kQueryKey = "polar-query";

// Body bytes are counted as they are written (request_started: "wrote-body-data").
void respond_text(SoupServerMessage *message, guint status, const char *content_type, const std::string &body) {
  soup_server_message_set_status(message, status, nullptr);
  soup_server_message_set_response(message, content_type, SOUP_MEMORY_COPY, body.data(), body.size());
}

// A refusal before any handler: one line of text, and the connection is closed after it
// (whatever else the client sent on it is not read).
void refuse(SoupServerMessage *message, guint status, const std::string &why) {
  soup_message_headers_replace(soup_server_message_get_response_headers(message), "Connection", "close");
  respond_text(message, status, "text/plain; charset=utf-8", why + "\n");
}

std::string url_host(const std::string &endpoint) { return endpoint.substr(0, endpoint.rfind(':')); }

} // namespace

struct WebServer::Impl {
  HttpConfig http;
  WebSource *source = nullptr;
  AccessPolicy access;
  HttpCounters counters;
  std::unique_ptr<GMainContext, MainContextUnref> context{g_main_context_new()};
  std::unique_ptr<GMainLoop, MainLoopUnref> loop{g_main_loop_new(context.get(), FALSE)};
  GObjectPtr<SoupServer> server;
  std::string endpoint;
  std::thread thread;
  std::atomic<bool> stopping{false};
  bool stopped = false;
  std::atomic<int> connections{0}; // messages started and not yet finalized (one per open connection)
  int max_connections = 0;
  std::mutex routes_mutex;
  std::map<std::string, Handler> exact;                   // "/metrics"
  std::vector<std::pair<std::string, Handler>> prefixes; // "/assets/", in the order added
  std::unique_ptr<LiveView> live_view;                    // after the routes: it adds its own

  std::optional<Handler> route(const std::string &path) {
    std::lock_guard lock(routes_mutex);
    if (auto it = exact.find(path); it != exact.end())
      return it->second;
    for (const auto &[prefix, handler] : prefixes)
      if (path.rfind(prefix, 0) == 0)
        return handler;
    return std::nullopt;
  }

  // After the headers, before any body is read: everything a request is refused for.
  void check(SoupServerMessage *message) {
    counters.requests.fetch_add(1);
    if (connections.load() > max_connections)
      return refuse(message, SOUP_STATUS_SERVICE_UNAVAILABLE,
                    "too many connections (" + std::to_string(max_connections) +
                        " at most: [http] max_viewers + " + std::to_string(kSpareConnections) + "); retry later");
    const char *method = soup_server_message_get_method(message);
    if (method != SOUP_METHOD_GET && method != SOUP_METHOD_HEAD) {
      counters.requests_rejected.fetch_add(1);
      soup_message_headers_replace(soup_server_message_get_response_headers(message), "Allow", "GET, HEAD");
      return refuse(message, SOUP_STATUS_METHOD_NOT_ALLOWED,
                    std::string("method ") + method + " is not allowed: polard's HTTP endpoint is read-only (GET, HEAD)");
    }
    // Read-only: a request body is never read (the refusal closes the connection instead).
    SoupMessageHeaders *headers = soup_server_message_get_request_headers(message);
    if (soup_message_headers_get_encoding(headers) != SOUP_ENCODING_NONE &&
        !(soup_message_headers_get_encoding(headers) == SOUP_ENCODING_CONTENT_LENGTH &&
          soup_message_headers_get_content_length(headers) == 0)) {
      counters.requests_rejected.fetch_add(1);
      return refuse(message, SOUP_STATUS_REQUEST_ENTITY_TOO_LARGE,
                    "a request body is not accepted: polard's HTTP endpoint is read-only");
    }
    auto query = decode_query(g_uri_get_query(soup_server_message_get_uri(message)));
    if (!query.ok()) {
      counters.requests_rejected.fetch_add(1);
      return refuse(message, SOUP_STATUS_BAD_REQUEST, query.message());
    }
    std::optional<std::string> query_token;
    if (auto it = query->find("token"); it != query->end()) {
      query_token = it->second;
      query->erase(it);
    }
    if (!access.allows(soup_message_headers_get_one(headers, "Authorization"), query_token)) {
      counters.requests_denied.fetch_add(1);
      soup_message_headers_replace(soup_server_message_get_response_headers(message), "WWW-Authenticate",
                                   "Bearer realm=\"polard\"");
      return refuse(message, SOUP_STATUS_UNAUTHORIZED,
                    query_token || soup_message_headers_get_one(headers, "Authorization")
                        ? "wrong token"
                        : "a token is required: \"Authorization: Bearer TOKEN\" or ?token=TOKEN ([http] token_file)");
    }
    g_object_set_data_full(G_OBJECT(message), kQueryKey, new Query(std::move(*query)),
                           [](gpointer q) { delete static_cast<Query *>(q); });
  }

  // After check() passed (libsoup skips this for a message check() answered).
  void dispatch(SoupServerMessage *message, const char *path) {
    const auto *query = static_cast<const Query *>(g_object_get_data(G_OBJECT(message), kQueryKey));
    auto handler = route(path);
    if (!handler || !query) {
      counters.requests_rejected.fetch_add(1);
      return respond_text(message, SOUP_STATUS_NOT_FOUND, "text/plain; charset=utf-8",
                          std::string("no such page: ") + path + "\n");
    }
    (*handler)(message, path, *query);
  }

  void request_started(SoupServerMessage *message) {
    // Counted until the message is finalized: libsoup emits neither request-finished nor
    // request-aborted for a connection closed before it sent a request line.
    connections.fetch_add(1);
    g_object_weak_ref(
        G_OBJECT(message), +[](gpointer self, GObject *) { static_cast<Impl *>(self)->connections.fetch_sub(1); },
        this);
    // libsoup 3.2 has no idle or read timeout of its own: the socket's timeout makes a
    // read or write that waits longer fail (G_IO_ERROR_TIMED_OUT), which closes the
    // connection. A paused message (a stream between pictures) does not wait on the socket.
    if (GSocket *socket = soup_server_message_get_socket(message))
      g_socket_set_timeout(socket, guint(http.stall_timeout_s + 5));
    g_signal_connect(message, "wrote-body-data", G_CALLBACK(+[](SoupServerMessage *, guint bytes, gpointer self) {
                       static_cast<Impl *>(self)->counters.bytes_sent.fetch_add(bytes);
                     }),
                     this);
  }

  void serve_metrics(SoupServerMessage *message) {
    respond_text(message, SOUP_STATUS_OK, kMetricsContentType, metrics_text(source->status()));
  }
  void serve_health(SoupServerMessage *message) {
    const Health h = health_of(source->status());
    respond_text(message, h.ok ? SOUP_STATUS_OK : SOUP_STATUS_SERVICE_UNAVAILABLE, "text/plain; charset=utf-8",
                 h.reason + "\n");
  }
};

WebServer::WebServer() : impl_(std::make_unique<Impl>()) {}

WebServer::~WebServer() {
  stop();
  // The live view after the web thread (its handlers ran there) and after the pipeline
  // stopped showing it frames (the daemon destroys the server after stopping the pipeline);
  // the server last, while the counters its messages' finalizers touch still exist.
  impl_->live_view.reset();
  impl_->server.reset();
  impl_->loop.reset();
  impl_->context.reset(); // sources left in it (a queued call, a message's last reference) go now
}

Result<std::unique_ptr<WebServer>> WebServer::create(const DaemonConfig &config, WebSource &source) {
  const HttpConfig &http = config.http;
  if (!http.enabled())
    return Status::error("[http] endpoint is not set: no HTTP server to start");
  auto access = AccessPolicy::load(config);
  if (!access.ok())
    return access.status();
  std::unique_ptr<WebServer> web(new WebServer());
  Impl &d = *web->impl_;
  d.http = http;
  d.source = &source;
  d.access = std::move(*access);
  d.max_connections = http.max_viewers + kSpareConnections;

  // The server, its listener and every connection's sources belong to the web thread's
  // context: created with it as the thread-default here (which acquires it: it is released
  // before the web thread starts), then run only by that thread.
  g_main_context_push_thread_default(d.context.get());
  struct PopContext {
    GMainContext *c;
    void pop() {
      if (c)
        g_main_context_pop_thread_default(std::exchange(c, nullptr));
    }
    ~PopContext() { pop(); }
  } pop{d.context.get()};

  d.server.reset(SOUP_SERVER(soup_server_new("server-header", "polard", "tls-certificate", d.access.certificate(),
                                             nullptr)));
  soup_server_add_early_handler(
      d.server.get(), nullptr,
      +[](SoupServer *, SoupServerMessage *message, const char *, GHashTable *, gpointer self) {
        static_cast<Impl *>(self)->check(message);
      },
      &d, nullptr);
  soup_server_add_handler(
      d.server.get(), nullptr,
      +[](SoupServer *, SoupServerMessage *message, const char *path, GHashTable *, gpointer self) {
        static_cast<Impl *>(self)->dispatch(message, path);
      },
      &d, nullptr);
  g_signal_connect(d.server.get(), "request-started", G_CALLBACK(+[](SoupServer *, SoupServerMessage *m, gpointer self) {
                     static_cast<Impl *>(self)->request_started(m);
                   }),
                   &d);

  web->add("/metrics", [&d](SoupServerMessage *m, const std::string &, const Query &) { d.serve_metrics(m); });
  web->add("/healthz", [&d](SoupServerMessage *m, const std::string &, const Query &) { d.serve_health(m); });
  d.live_view = std::make_unique<LiveView>(*web, source, http, publish::snapshot_plane_kinds(config));

  // Bind: the host as getaddrinfo resolves it (GResolver), its first address.
  const std::string host_text = url_host(http.endpoint);
  std::string host = host_text;
  if (host.size() > 2 && host.front() == '[')
    host = host.substr(1, host.size() - 2);
  const auto port = guint16(std::stoi(http.endpoint.substr(http.endpoint.rfind(':') + 1)));
  GError *error = nullptr;
  GObjectPtr<GInetAddress> address(g_inet_address_new_from_string(host.c_str()));
  if (!address) {
    GObjectPtr<GResolver> resolver(g_resolver_get_default());
    GList *found = g_resolver_lookup_by_name(resolver.get(), host.c_str(), nullptr, &error);
    if (!found) {
      std::string message = "[http] endpoint = '" + http.endpoint + "': host '" + host + "' does not resolve: " +
                            (error ? error->message : "no address");
      g_clear_error(&error);
      return Status::error(message);
    }
    address.reset(G_INET_ADDRESS(g_object_ref(found->data)));
    g_resolver_free_addresses(found);
  }
  GObjectPtr<GSocketAddress> socket_address(g_inet_socket_address_new(address.get(), port));
  const auto options = d.access.tls() ? SOUP_SERVER_LISTEN_HTTPS : SoupServerListenOptions(0);
  if (!soup_server_listen(d.server.get(), socket_address.get(), options, &error)) {
    std::string message = "[http] endpoint = '" + http.endpoint + "': cannot listen: " +
                          (error ? error->message : "unknown error");
    g_clear_error(&error);
    return Status::error(message);
  }
  guint bound_port = port;
  if (GSList *listeners = soup_server_get_listeners(d.server.get())) {
    GObjectPtr<GSocketAddress> local(g_socket_get_local_address(G_SOCKET(listeners->data), nullptr));
    if (local && G_IS_INET_SOCKET_ADDRESS(local.get()))
      bound_port = g_inet_socket_address_get_port(G_INET_SOCKET_ADDRESS(local.get()));
    g_slist_free(listeners);
  }
  d.endpoint = std::string(d.access.tls() ? "https://" : "http://") + host_text + ":" + std::to_string(bound_port);

  pop.pop();
  d.thread = std::thread([&d] {
    pthread_setname_np(pthread_self(), "polar-http");
    g_main_context_push_thread_default(d.context.get());
    g_main_loop_run(d.loop.get());
    g_main_context_pop_thread_default(d.context.get());
  });
  return web;
}

void WebServer::stop() {
  Impl &d = *impl_;
  if (d.stopped)
    return;
  d.stopped = true;
  d.stopping = true;
  if (d.thread.joinable()) {
    // On the web thread: close the listener and every connection (their messages end while
    // the live view still exists), then leave the loop.
    g_main_context_invoke(
        d.context.get(),
        +[](gpointer self) -> gboolean {
          auto &impl = *static_cast<Impl *>(self);
          soup_server_disconnect(impl.server.get());
          g_main_loop_quit(impl.loop.get());
          return G_SOURCE_REMOVE;
        },
        &d);
    d.thread.join();
  }
  // Sources still attached (queued calls, a part's timers) are destroyed with the context,
  // without running. The live view stays until the destructor: the pipeline may still show
  // it frames until it stops.
}

const std::string &WebServer::endpoint() const { return impl_->endpoint; }

void WebServer::fill_stats(v1::HttpStats &stats) const {
  const Impl &d = *impl_;
  d.counters.fill(stats);
  stats.set_endpoint(d.endpoint);
  stats.set_tls(d.access.tls());
  stats.set_token_required(d.access.token_required());
  stats.set_max_viewers(std::uint32_t(d.http.max_viewers));
  stats.set_view_fps(d.http.view_fps);
}

FrameObserver &WebServer::frame_observer() { return impl_->live_view->frame_observer(); }

void WebServer::add(const std::string &path, Handler handler) {
  Impl &d = *impl_;
  std::lock_guard lock(d.routes_mutex);
  if (!path.empty() && path.back() == '/' && path != "/")
    d.prefixes.emplace_back(path, std::move(handler));
  else
    d.exact[path] = std::move(handler);
}

void WebServer::run_on_web_thread(std::function<void()> fn) {
  Impl &d = *impl_;
  if (d.stopping)
    return;
  struct Call {
    Impl *impl;
    std::function<void()> fn;
  };
  GSource *source = g_idle_source_new();
  g_source_set_priority(source, G_PRIORITY_DEFAULT);
  g_source_set_callback(
      source,
      +[](gpointer data) -> gboolean {
        auto *call = static_cast<Call *>(data);
        if (!call->impl->stopping)
          call->fn();
        return G_SOURCE_REMOVE;
      },
      new Call{&d, std::move(fn)}, [](gpointer data) { delete static_cast<Call *>(data); });
  g_source_attach(source, d.context.get());
  g_source_unref(source);
}

GMainContext *WebServer::context() { return impl_->context.get(); }

HttpCounters &WebServer::counters() { return impl_->counters; }

} // namespace polar::web
