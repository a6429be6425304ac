#include "web/live_view.h"

#include <gio/gio.h>
#include <sys/socket.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <list>
#include <numbers>
#include <optional>

#include "core/log.h"
#include "views/json_text.h"
#include "web/live_assets.h"
#include "web/view_tap.h"
#include "web/viewer_pacer.h"

namespace polar::web {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr const char *kBoundary = "polard-frame";
constexpr auto kTick = 50ms;           // viewers' held pictures and stalls are looked at this often
constexpr auto kPixelFresh = 2s;       // a view frame this recent answers /api/pixel at once
constexpr auto kPixelWait = 3s;        // else the next frame, for at most this long (then 504)
constexpr auto kSnapshotWait = 5s;     // /snapshot.zip: the next frame within this (then 504)
constexpr int kViewerSendBuffer = 256 * 1024; // SO_SNDBUF of a live stream's socket (the kernel doubles it)

// GBytes over shared bytes: the JPEG a viewer's part sends is the one every viewer shares.
GBytes *shared_bytes(const std::shared_ptr<const std::vector<std::uint8_t>> &data) {
  auto *keep = new std::shared_ptr<const std::vector<std::uint8_t>>(data);
  return g_bytes_new_with_free_func(data->data(), data->size(),
                                    [](gpointer p) { delete static_cast<std::shared_ptr<const std::vector<std::uint8_t>> *>(p); },
                                    keep);
}

GBytes *owned_bytes(std::vector<std::uint8_t> data) {
  auto *keep = new std::vector<std::uint8_t>(std::move(data));
  return g_bytes_new_with_free_func(keep->data(), keep->size(),
                                    [](gpointer p) { delete static_cast<std::vector<std::uint8_t> *>(p); }, keep);
}

GBytes *string_bytes(const std::string &s) { return g_bytes_new(s.data(), s.size()); }

// Sets status, type and body (taken); the server's wrapper counts the bytes as written.
void respond(SoupServerMessage *message, guint status, const char *content_type, GBytes *body) {
  soup_server_message_set_status(message, status, nullptr);
  auto *headers = soup_server_message_get_response_headers(message);
  soup_message_headers_replace(headers, "Cache-Control", "no-store");
  soup_message_headers_set_content_type(headers, content_type, nullptr);
  soup_message_body_append_bytes(soup_server_message_get_response_body(message), body);
  g_bytes_unref(body);
}

void respond_text(SoupServerMessage *message, guint status, const std::string &text) {
  respond(message, status, "text/plain; charset=utf-8", string_bytes(text + "\n"));
}

// A request answered later on the web thread with another thread's result: the message is
// paused and kept alive, and a client gone meanwhile ("finished") is not answered.
class PendingReply {
public:
  explicit PendingReply(SoupServerMessage *message) : message_(SOUP_SERVER_MESSAGE(g_object_ref(message))) {
    finished_handler_ = g_signal_connect(message_, "finished", G_CALLBACK(+[](SoupServerMessage *, gpointer self) {
                                           static_cast<PendingReply *>(self)->finished_ = true;
                                         }),
                                         this);
    soup_server_message_pause(message_);
  }
  ~PendingReply() {
    g_signal_handler_disconnect(message_, finished_handler_);
    g_object_unref(message_);
  }
  PendingReply(const PendingReply &) = delete;
  PendingReply &operator=(const PendingReply &) = delete;

  SoupServerMessage *message() const { return message_; }
  // On the web thread; `body` is taken. False when the client is gone.
  bool answer(guint status, const char *content_type, GBytes *body) {
    if (finished_) {
      g_bytes_unref(body);
      return false;
    }
    respond(message_, status, content_type, body);
    soup_server_message_unpause(message_);
    return true;
  }
  void answer_text(guint status, const std::string &text) {
    (void)answer(status, "text/plain; charset=utf-8", string_bytes(text + "\n"));
  }

private:
  SoupServerMessage *message_;
  gulong finished_handler_ = 0;
  bool finished_ = false;
};

std::string number(double v) {
  if (!std::isfinite(v))
    return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

} // namespace

struct LiveView::Impl {
  struct Viewer {
    Impl *owner = nullptr;
    SoupServerMessage *message = nullptr; // a reference of ours
    views::View view = views::View::Composite;
    ViewerPacer pacer;
    std::shared_ptr<const ViewPicture> held; // the newest not yet sent
    int chunks_unwritten = 0;                // of the part in writing
    bool dropping = false;
    gulong wrote_chunk = 0, finished = 0;
    std::list<std::unique_ptr<Viewer>>::iterator self;

    Viewer(double fps, Clock::duration stall) : pacer(fps, stall) {}
    ~Viewer() {
      g_signal_handler_disconnect(message, wrote_chunk);
      g_signal_handler_disconnect(message, finished);
      g_object_unref(message);
    }
  };

  Impl(WebRoutes &r, WebSource &s, const HttpConfig &c, std::vector<v1::PlaneKind> snapshot_planes)
      : routes(r), source(s), config(c), counters(r.counters()),
        tap(
            c, counters,
            [this](std::shared_ptr<const ViewPicture> p) {
              routes.run_on_web_thread([this, p = std::move(p)] { deliver(p); });
            },
            std::move(snapshot_planes)),
        page(live_page()) {}

  ~Impl() {
    if (ticker) {
      g_source_destroy(ticker);
      g_source_unref(ticker);
    }
    viewers.clear();
  }

  WebRoutes &routes;
  WebSource &source;
  const HttpConfig config;
  HttpCounters &counters;
  ViewTap tap;
  const std::string page;
  // Web thread only, from here on.
  std::list<std::unique_ptr<Viewer>> viewers;
  std::shared_ptr<const ViewPicture> newest[views::kAllViews.size()];
  GSource *ticker = nullptr;

  void add_routes();
  void serve_page(SoupServerMessage *m);
  void serve_asset(SoupServerMessage *m, const std::string &path);
  void serve_status(SoupServerMessage *m);
  void serve_pixel(SoupServerMessage *m, const Query &q);
  void serve_snapshot(SoupServerMessage *m);
  void serve_stream(SoupServerMessage *m, const Query &q);

  void deliver(const std::shared_ptr<const ViewPicture> &picture);
  void send(Viewer &v, const std::shared_ptr<const ViewPicture> &picture);
  void part_written(Viewer &v);
  void tick();
  void drop_slow(Viewer &v);
  void remove(Viewer &v);
  void start_ticker();
};

void LiveView::Impl::add_routes() {
  routes.add("/", [this](SoupServerMessage *m, const std::string &path, const Query &) {
    if (path != "/")
      return respond_text(m, SOUP_STATUS_NOT_FOUND, "no such page: " + path);
    serve_page(m);
  });
  routes.add("/assets/", [this](SoupServerMessage *m, const std::string &path, const Query &) { serve_asset(m, path); });
  routes.add("/api/status", [this](SoupServerMessage *m, const std::string &, const Query &) { serve_status(m); });
  routes.add("/api/pixel", [this](SoupServerMessage *m, const std::string &, const Query &q) { serve_pixel(m, q); });
  routes.add("/snapshot.zip", [this](SoupServerMessage *m, const std::string &, const Query &) { serve_snapshot(m); });
  routes.add("/stream.mjpg", [this](SoupServerMessage *m, const std::string &, const Query &q) { serve_stream(m, q); });
}

void LiveView::Impl::serve_page(SoupServerMessage *m) {
  respond(m, SOUP_STATUS_OK, "text/html; charset=utf-8", string_bytes(page));
}

void LiveView::Impl::serve_asset(SoupServerMessage *m, const std::string &path) {
  const std::string name = path.substr(std::string("/assets/").size());
  LiveAsset asset = live_asset(name);
  if (!asset.bytes)
    return respond_text(m, SOUP_STATUS_NOT_FOUND, "no such asset: " + path);
  respond(m, SOUP_STATUS_OK, asset.content_type, asset.bytes.release());
}

void LiveView::Impl::serve_status(SoupServerMessage *m) {
  respond(m, SOUP_STATUS_OK, "application/json", string_bytes(views::json_of(source.status(), true)));
}

void LiveView::Impl::serve_pixel(SoupServerMessage *m, const Query &q) {
  auto args = pixel_arguments(q);
  if (!args.ok())
    return respond_text(m, SOUP_STATUS_BAD_REQUEST, args.message());
  const long x = args->x, y = args->y;
  // Answered from a view frame (on whichever thread has it) into the message, on the web thread.
  auto answer = [x, y](PendingReply *reply, const std::shared_ptr<const ViewFrame> &f) {
    if (!f)
      return reply->answer_text(SOUP_STATUS_GATEWAY_TIMEOUT,
                                "no frame was published within " + std::to_string(kPixelWait.count()) + " s");
    if (x >= f->full_width || y >= f->full_height) {
      const bool bad_x = x >= f->full_width;
      return reply->answer_text(SOUP_STATUS_BAD_REQUEST,
                                std::string(bad_x ? "x = " : "y = ") + std::to_string(bad_x ? x : y) + " is outside 0.." +
                                    std::to_string((bad_x ? f->full_width : f->full_height) - 1) + " (the frame is " +
                                    std::to_string(f->full_width) + "x" + std::to_string(f->full_height) + " pixels)");
    }
    const int vx = std::min(int(x / f->factor), f->planes.s0.width() - 1);
    const int vy = std::min(int(y / f->factor), f->planes.s0.height() - 1);
    const std::string json = "{\"x\":" + std::to_string(x) + ",\"y\":" + std::to_string(y) +
                             ",\"frame_id\":" + std::to_string(f->header.frame_id()) +
                             ",\"width\":" + std::to_string(f->full_width) + ",\"height\":" + std::to_string(f->full_height) +
                             ",\"downscale\":" + std::to_string(f->factor) + ",\"view_x\":" + std::to_string(vx) +
                             ",\"view_y\":" + std::to_string(vy) + ",\"s0\":" + number(f->planes.s0.at(vx, vy)) +
                             ",\"aolp_deg\":" + number(f->planes.aolp.at(vx, vy) * 180.0 / std::numbers::pi) +
                             ",\"dolp\":" + number(f->planes.dolp.at(vx, vy)) + "}";
    (void)reply->answer(SOUP_STATUS_OK, "application/json", string_bytes(json));
  };
  auto latest = tap.latest();
  if (latest && Clock::now() - latest->made < kPixelFresh) {
    // Not paused: PendingReply pauses, answer() unpauses, all within this handler.
    PendingReply reply(m);
    answer(&reply, latest);
    return;
  }
  auto reply = std::make_shared<PendingReply>(m);
  const bool asked = tap.request_frame(Clock::now() + kPixelWait, [this, reply, answer](std::shared_ptr<const ViewFrame> f) {
    routes.run_on_web_thread([reply, answer, f = std::move(f)] { answer(reply.get(), f); });
  });
  if (!asked)
    reply->answer_text(SOUP_STATUS_SERVICE_UNAVAILABLE, "too many pixel requests are waiting for a frame; retry");
}

void LiveView::Impl::serve_snapshot(SoupServerMessage *m) {
  auto reply = std::make_shared<PendingReply>(m);
  const bool asked = tap.request_snapshot(Clock::now() + kSnapshotWait, [this, reply](SnapshotOutcome outcome) {
    routes.run_on_web_thread([this, reply, outcome = std::move(outcome)]() mutable {
      switch (outcome.kind) {
      case SnapshotOutcome::Kind::Made: {
        auto *headers = soup_server_message_get_response_headers(reply->message());
        const std::string disposition = "attachment; filename=\"" + outcome.file_name + "\"";
        soup_message_headers_replace(headers, "Content-Disposition", disposition.c_str());
        if (reply->answer(SOUP_STATUS_OK, "application/zip", owned_bytes(std::move(outcome.zip))))
          ++counters.snapshots;
        return;
      }
      case SnapshotOutcome::Kind::NoFrame:
        return reply->answer_text(SOUP_STATUS_GATEWAY_TIMEOUT, "no snapshot: " + outcome.error + " (within " +
                                                                   std::to_string(kSnapshotWait.count()) + " s)");
      case SnapshotOutcome::Kind::Failed:
        log_warning("http", "snapshot failed: " + outcome.error);
        return reply->answer_text(SOUP_STATUS_INTERNAL_SERVER_ERROR, "snapshot failed: " + outcome.error);
      }
    });
  });
  if (!asked) {
    soup_message_headers_replace(soup_server_message_get_response_headers(m), "Retry-After", "2");
    reply->answer_text(SOUP_STATUS_SERVICE_UNAVAILABLE, "another snapshot is being made; retry when it is done");
  }
}

void LiveView::Impl::serve_stream(SoupServerMessage *m, const Query &q) {
  auto parsed = stream_arguments(q);
  if (!parsed.ok())
    return respond_text(m, SOUP_STATUS_BAD_REQUEST, parsed.message());
  const views::View view = *parsed;
  if (viewers.size() >= std::size_t(config.max_viewers)) {
    ++counters.viewers_refused;
    soup_message_headers_replace(soup_server_message_get_response_headers(m), "Retry-After", "5");
    return respond_text(m, SOUP_STATUS_SERVICE_UNAVAILABLE,
                        std::to_string(viewers.size()) + " live streams are open, [http] max_viewers = " +
                            std::to_string(config.max_viewers) + "; retry later");
  }
  const std::string type = std::string("multipart/x-mixed-replace; boundary=") + kBoundary;
  if (soup_server_message_get_method(m) == std::string_view("HEAD")) {
    soup_server_message_set_status(m, SOUP_STATUS_OK, nullptr);
    soup_message_headers_set_content_type(soup_server_message_get_response_headers(m), type.c_str(), nullptr);
    return;
  }
  soup_server_message_set_status(m, SOUP_STATUS_OK, nullptr);
  auto *headers = soup_server_message_get_response_headers(m);
  soup_message_headers_set_encoding(headers, SOUP_ENCODING_CHUNKED);
  soup_message_headers_set_content_type(headers, type.c_str(), nullptr);
  soup_message_headers_replace(headers, "Cache-Control", "no-store");
  soup_message_headers_replace(headers, "X-Content-Type-Options", "nosniff");
  // Parts written are let go at once, so the body never holds more than the part in writing.
  soup_message_body_set_accumulate(soup_server_message_get_response_body(m), FALSE);

  // A small send buffer, so that "took its part" means the viewer read it: with the
  // kernel's default (up to 4 MiB) a viewer that stopped reading still takes pictures for
  // many seconds before its stall can be seen. 256 KiB still carries tens of MB/s on a LAN.
  if (GSocket *socket = soup_server_message_get_socket(m)) {
    GError *error = nullptr;
    if (!g_socket_set_option(socket, SOL_SOCKET, SO_SNDBUF, kViewerSendBuffer, &error)) {
      log_warning("http", std::string("viewer socket: SO_SNDBUF not set: ") + error->message);
      g_error_free(error);
    }
  }
  auto viewer = std::make_unique<Viewer>(config.view_fps, std::chrono::seconds(config.stall_timeout_s));
  Viewer &v = *viewer;
  v.owner = this;
  v.message = SOUP_SERVER_MESSAGE(g_object_ref(m));
  v.view = view;
  v.wrote_chunk = g_signal_connect(m, "wrote-chunk", G_CALLBACK(+[](SoupServerMessage *, gpointer p) {
                                     auto *self = static_cast<Viewer *>(p);
                                     if (--self->chunks_unwritten == 0)
                                       self->owner->part_written(*self);
                                   }),
                                   &v);
  v.finished = g_signal_connect(m, "finished", G_CALLBACK(+[](SoupServerMessage *, gpointer p) {
                                  auto *self = static_cast<Viewer *>(p);
                                  self->owner->remove(*self);
                                }),
                                &v);
  viewers.push_back(std::move(viewer));
  v.self = std::prev(viewers.end());
  counters.viewers = std::uint32_t(viewers.size());
  ++counters.viewers_total;
  tap.add_viewer(view);
  start_ticker();
  // The newest picture of this view at once, so that the page shows something before the next.
  if (const auto &p = newest[std::size_t(view)])
    if (v.pacer.offer(Clock::now()) == ViewerPacer::Offer::Send)
      send(v, p);
}

void LiveView::Impl::deliver(const std::shared_ptr<const ViewPicture> &picture) {
  newest[std::size_t(picture->view)] = picture;
  const auto now = Clock::now();
  for (auto &vp : viewers) {
    Viewer &v = *vp;
    if (v.view != picture->view || v.dropping)
      continue;
    switch (v.pacer.offer(now)) {
    case ViewerPacer::Offer::Send: send(v, picture); break;
    case ViewerPacer::Offer::Replaced: ++counters.pictures_skipped; [[fallthrough]];
    case ViewerPacer::Offer::Held: v.held = picture; break;
    }
  }
}

// One part: its headers, the JPEG (shared, not copied) and the line end before the next
// boundary; "wrote-chunk" counts them out.
void LiveView::Impl::send(Viewer &v, const std::shared_ptr<const ViewPicture> &picture) {
  const std::string head = std::string("--") + kBoundary + "\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                           std::to_string(picture->jpeg->size()) + "\r\nX-Frame-Id: " +
                           std::to_string(picture->frame_id) + "\r\n\r\n";
  auto *body = soup_server_message_get_response_body(v.message);
  GBytes *h = string_bytes(head);
  GBytes *jpeg = shared_bytes(picture->jpeg);
  GBytes *tail = g_bytes_new_static("\r\n", 2);
  for (GBytes *b : {h, jpeg, tail}) {
    soup_message_body_append_bytes(body, b);
    g_bytes_unref(b);
  }
  v.chunks_unwritten = 3;
  v.held.reset();
  v.pacer.sent(Clock::now());
  ++counters.pictures_sent;
  soup_server_message_unpause(v.message);
}

void LiveView::Impl::part_written(Viewer &v) {
  v.pacer.taken();
  if (v.held && !v.dropping && v.pacer.due(Clock::now()))
    send(v, v.held);
}

void LiveView::Impl::tick() {
  const auto now = Clock::now();
  for (auto &vp : viewers) {
    Viewer &v = *vp;
    if (v.dropping)
      continue;
    if (v.pacer.stalled(now))
      drop_slow(v);
    else if (v.held && v.pacer.due(now))
      send(v, v.held);
  }
}

// Its socket is shut down: the write waiting on it fails, libsoup closes the connection and
// "finished" removes the viewer. The picture it held is let go now.
void LiveView::Impl::drop_slow(Viewer &v) {
  v.dropping = true;
  v.held.reset();
  ++counters.viewers_dropped_slow;
  g_autofree char *peer = nullptr;
  if (GSocketAddress *a = soup_server_message_get_remote_address(v.message))
    peer = g_socket_connectable_to_string(G_SOCKET_CONNECTABLE(a));
  log_info("http", std::string("live viewer ") + (peer ? peer : "?") + " disconnected: it took nothing for " +
                       std::to_string(config.stall_timeout_s) + " s ([http] stall_timeout_s)");
  if (GSocket *socket = soup_server_message_get_socket(v.message))
    g_socket_shutdown(socket, TRUE, TRUE, nullptr);
}

void LiveView::Impl::remove(Viewer &v) {
  tap.remove_viewer(v.view);
  viewers.erase(v.self); // destroys v
  counters.viewers = std::uint32_t(viewers.size());
  if (viewers.empty() && ticker) {
    g_source_destroy(ticker);
    g_source_unref(ticker);
    ticker = nullptr;
  }
}

void LiveView::Impl::start_ticker() {
  if (ticker)
    return;
  ticker = g_timeout_source_new(guint(std::chrono::milliseconds(kTick).count()));
  g_source_set_callback(
      ticker,
      [](gpointer self) -> gboolean {
        static_cast<Impl *>(self)->tick();
        return G_SOURCE_CONTINUE;
      },
      this, nullptr);
  g_source_attach(ticker, routes.context());
}

LiveView::LiveView(WebRoutes &routes, WebSource &source, const HttpConfig &config,
                   std::vector<v1::PlaneKind> snapshot_planes)
    : impl_(std::make_unique<Impl>(routes, source, config, std::move(snapshot_planes))) {
  impl_->add_routes();
}

LiveView::~LiveView() = default;

FrameObserver &LiveView::frame_observer() { return impl_->tap; }

} // namespace polar::web
