#pragma once
// polard's HTTP endpoint ([http]; docs/web.md): one libsoup 3 server on its own thread
// ("polar-http", its own GMainContext), read-only. It checks every request before a
// handler runs (web/web_routes.h: method, token, query), serves /metrics
// (web/metrics_text.h) and /healthz (web/health.h), and the live view (web/live_view.h).
//
// Access: a loopback endpoint may run plain HTTP without a token. A non-loopback one needs
// TLS (tls_certificate + tls_key) and a token (token_file), or [security]
// allow_insecure_remote = true (then polard warns at every start), as for ZeroMQ.
#include <memory>
#include <string>

#include "config/daemon_config.h"
#include "core/status.h"
#include "pipeline/frame_observer.h"
#include "polar/v1/control.pb.h"
#include "web/web_routes.h"
#include "web/web_source.h"

namespace polar::web {

class WebServer final : public WebRoutes {
public:
  // Validates [http] against `config` (endpoint, TLS files, token file, the non-loopback
  // rule; errors name the key and the value), binds, and starts the web thread. `source`
  // must outlive the server.
  static Result<std::unique_ptr<WebServer>> create(const DaemonConfig &config, WebSource &source);
  ~WebServer() override; // stop(), then the live view: destroy it after the pipeline stopped showing it frames
  WebServer(const WebServer &) = delete;
  WebServer &operator=(const WebServer &) = delete;

  // Closes the listening socket and every connection, and joins the web thread.
  void stop();

  // "http://HOST:PORT" or "https://...", as bound (an ephemeral port resolved).
  const std::string &endpoint() const;
  // StatusReply.http: endpoint, tls, token_required, limits and every counter. Any thread.
  void fill_stats(v1::HttpStats &stats) const;
  // The live view's, for FramePipeline::set_observer.
  FrameObserver &frame_observer();

  // WebRoutes
  void add(const std::string &path, Handler handler) override;
  void run_on_web_thread(std::function<void()> fn) override;
  GMainContext *context() override;
  HttpCounters &counters() override;

private:
  WebServer();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace polar::web
