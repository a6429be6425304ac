// Issue 18: the live view (web/live_view.h; docs/web.md, "The live page") as it runs in the
// field: polar-fake-camera on loopback, polard with [http] on an ephemeral port. A viewer
// that stops reading is disconnected after [http] stall_timeout_s while another viewer
// keeps getting pictures, and polard's memory (VmRSS) does not grow meanwhile; the page,
// /api/status, /api/pixel, /snapshot.zip and max_viewers answer as documented; the zip holds
// validity.png and aolp_sigma.tiff exactly when [publish] planes has polard compute them.
//
// The streams are read from plain sockets: a viewer that stops reading needs a socket whose
// receive buffer is small and that the test stops reading; the other requests go through
// libsoup's client.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <gtest/gtest.h>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include <libsoup/soup.h>

#include "child_process.h"
#include "control_request.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct HttpReply {
  guint status = 0;
  std::string content_type, disposition, body, error;
};

// One GET with libsoup's client.
HttpReply get(const std::string &url) {
  HttpReply reply;
  SoupSession *session = soup_session_new();
  soup_session_set_timeout(session, 20);
  SoupMessage *message = soup_message_new("GET", url.c_str());
  GError *error = nullptr;
  GBytes *body = soup_session_send_and_read(session, message, nullptr, &error);
  if (body) {
    gsize size = 0;
    const auto *data = static_cast<const char *>(g_bytes_get_data(body, &size));
    reply.body.assign(data ? data : "", size);
    g_bytes_unref(body);
    reply.status = soup_message_get_status(message);
    auto *headers = soup_message_get_response_headers(message);
    if (const char *t = soup_message_headers_get_one(headers, "Content-Type"))
      reply.content_type = t;
    if (const char *d = soup_message_headers_get_one(headers, "Content-Disposition"))
      reply.disposition = d;
  } else {
    reply.error = error ? error->message : "no reply";
    g_clear_error(&error);
  }
  g_object_unref(message);
  g_object_unref(session);
  return reply;
}

// "http://127.0.0.1:PORT" -> PORT.
int port_of(const std::string &url) { return std::stoi(url.substr(url.rfind(':') + 1)); }

// A live stream read from a plain socket: the request line goes out, then the test reads
// (or stops reading) what comes back.
class StreamClient {
public:
  // `receive_buffer` > 0 shrinks SO_RCVBUF before connecting (a slow viewer's window).
  StreamClient(int port, const std::string &path, int receive_buffer = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (receive_buffer > 0)
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(std::uint16_t(port));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr *>(&a), sizeof a) == 0;
    const std::string request = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    if (connected_)
      connected_ = ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) == ssize_t(request.size());
  }
  ~StreamClient() {
    if (fd_ >= 0)
      ::close(fd_);
  }
  bool connected() const { return connected_; }

  // Reads for up to `timeout` or until `needle` was seen `count` times in all that was read
  // (counted across reads); false at the end of the stream or the timeout.
  bool read_until(const std::string &needle, int count, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (seen(needle) < count) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0 || !read_some(int(left)))
        return false;
    }
    return true;
  }
  // Reads until the server closes the connection (true) or the timeout.
  bool read_to_end(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0)
        return false;
      if (!read_some(int(left)))
        return closed_;
    }
  }
  int seen(const std::string &needle) const {
    int n = 0;
    for (auto at = text_.find(needle); at != std::string::npos; at = text_.find(needle, at + needle.size()))
      ++n;
    return n + counted_;
  }
  const std::string &head() const { return head_; }
  std::size_t bytes() const { return bytes_; }

private:
  // One read (false: closed, error or nothing within `timeout_ms`). Only the first bytes
  // and a tail are kept, so a long stream costs the test no memory.
  bool read_some(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0)
      return false;
    char buf[65536];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      closed_ = true;
      return false;
    }
    bytes_ += std::size_t(n);
    if (head_.size() < 4096)
      head_.append(buf, std::size_t(std::min<ssize_t>(n, ssize_t(4096 - head_.size()))));
    text_.append(buf, std::size_t(n));
    if (text_.size() > 1 << 20) { // count what is let go, keep a tail for a needle across reads
      const std::string tail = text_.substr(text_.size() - 256);
      counted_ += seen_in(text_.substr(0, text_.size() - 256));
      text_ = tail;
    }
    return true;
  }
  static int seen_in(const std::string &s) {
    int n = 0;
    const std::string needle = "--polard-frame";
    for (auto at = s.find(needle); at != std::string::npos; at = s.find(needle, at + needle.size()))
      ++n;
    return n;
  }

  int fd_ = -1;
  bool connected_ = false, closed_ = false;
  std::string head_, text_;
  int counted_ = 0; // boundaries in text let go (only "--polard-frame" is counted so)
  std::size_t bytes_ = 0;
};

class LiveViewTest : public test::LiveDaemonTest {
protected:
  LiveViewTest() : LiveDaemonTest("polard-live") {}

  v1::StatusReply status(const std::string &control) { return test::ask_status(context_, control); }
  // Polls status until `done` says yes (at most `timeout`); the last reply.
  template <typename F> v1::StatusReply wait_status(const std::string &control, F done, std::chrono::seconds timeout) {
    v1::StatusReply st;
    for (auto deadline = Clock::now() + timeout; Clock::now() < deadline; std::this_thread::sleep_for(200ms)) {
      st = status(control);
      if (done(st))
        break;
    }
    return st;
  }

  zmq::context_t context_{1};
};

TEST_F(LiveViewTest, ASlowViewerIsDisconnectedWithoutGrowingMemoryWhileOthersWatchOn) {
  const std::string serial = test::unique_serial("PL", "S");
  // Large pictures (full resolution, quality 100) at up to 20 a second: a queue per viewer would
  // grow by megabytes within the stall timeout.
  start_camera(serial, {"--width", "1024", "--height", "768", "--fps", "20"});
  const auto ep = start_daemon_with_http(write_config(
      serial, "[http]\nendpoint = 127.0.0.1:0\nview_fps = 20\nview_downscale = 1\njpeg_quality = 100\nstall_timeout_s = 6\n"));
  ASSERT_TRUE(daemon_ && !ep.http.empty());
  const int port = port_of(ep.http);
  auto streaming = wait_status(ep.control, [](const v1::StatusReply &s) { return s.frames_published() > 5; }, 30s);
  ASSERT_GT(streaming.frames_published(), 5u) << daemon_->output();

  // A viewer that reads everything, on a thread.
  std::atomic<bool> stop{false};
  std::atomic<int> good_parts{0};
  std::thread good([&] {
    StreamClient c(port, "/stream.mjpg?view=composite");
    while (!stop && c.connected()) {
      c.read_until("--polard-frame", c.seen("--polard-frame") + 1, 500ms);
      good_parts = c.seen("--polard-frame");
    }
  });
  // The slow one: a small receive window, one part read, then nothing.
  StreamClient slow(port, "/stream.mjpg?view=intensity", 4096);
  ASSERT_TRUE(slow.connected());
  ASSERT_TRUE(slow.read_until("--polard-frame", 1, 15s)) << slow.head();
  EXPECT_EQ(slow.head().rfind("HTTP/1.1 200", 0), 0u) << slow.head();
  EXPECT_NE(slow.head().find("multipart/x-mixed-replace; boundary=polard-frame"), std::string::npos) << slow.head();
  EXPECT_NE(slow.head().find("Content-Type: image/jpeg"), std::string::npos) << slow.head();

  // RSS moves by several MiB from sample to sample here (frames come and go in mmap'ed
  // storage), so medians are compared: over 2 s while the slow viewer's kernel buffers
  // fill, and over the last 1.5 s before polard drops it. A queue per viewer would have
  // grown by every picture skipped since.
  auto median = [](std::vector<long> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0L : v[v.size() / 2];
  };
  std::vector<long> baseline;
  for (int i = 0; i < 10; ++i, std::this_thread::sleep_for(200ms))
    baseline.push_back(test::resident_kib(daemon_->pid()));
  const auto before = wait_status(ep.control, [](const v1::StatusReply &s) { return s.http().viewers() == 2; }, 10s);
  EXPECT_EQ(before.http().viewers(), 2u);
  std::vector<std::pair<Clock::time_point, long>> stalled;
  v1::StatusReply after;
  for (auto deadline = Clock::now() + 30s; Clock::now() < deadline; std::this_thread::sleep_for(200ms)) {
    stalled.emplace_back(Clock::now(), test::resident_kib(daemon_->pid()));
    after = status(ep.control);
    if (after.http().viewers_dropped_slow() > 0)
      break;
  }
  const int good_at_drop = good_parts.load();
  EXPECT_EQ(after.http().viewers_dropped_slow(), 1u) << daemon_->output();
  std::vector<long> last;
  for (const auto &[t, kib] : stalled)
    if (t > stalled.back().first - 1500ms)
      last.push_back(kib);
  const long rss_before = median(baseline), rss_last = median(last);
  const auto skipped = after.http().pictures_skipped() - before.http().pictures_skipped();
  const double picture_kib =
      double(after.http().bytes_sent()) / 1024.0 / double(std::max<std::uint64_t>(1, after.http().pictures_sent()));
  std::cout << "slow viewer: RSS median " << rss_before << " KiB before, " << rss_last
            << " KiB in the last 1.5 s before the drop; " << skipped << " pictures skipped while stalled, ~"
            << int(picture_kib) << " KiB each (a queue would hold ~" << int(double(skipped) * picture_kib / 1024)
            << " MiB)\n";
  // The bound: RSS noise here (up to ~8 MiB between medians on a loaded machine, frames in
  // flight come and go), or half of what a queue of the skipped pictures would have held.
  const long queue_kib = long(double(skipped) * picture_kib);
  EXPECT_LT(rss_last - rss_before, std::max(8L * 1024, queue_kib / 2)) << "polard's memory grew while a viewer stalled";
  // Its connection closes once libsoup's write on it fails; the reading viewer stays.
  after = wait_status(ep.control, [](const v1::StatusReply &s) { return s.http().viewers() <= 1; }, 10s);
  EXPECT_EQ(after.http().viewers(), 1u) << "the reading viewer stays";
  EXPECT_GT(skipped, 0u) << "pictures came while the viewer stalled, each replacing the one held";
  EXPECT_TRUE(daemon_->wait_for_output("took nothing for 6 s ([http] stall_timeout_s)", 5s)) << daemon_->output();

  // The slow viewer's connection was closed by polard: what was buffered, then the end.
  EXPECT_TRUE(slow.read_to_end(15s)) << "polard did not close the stalled stream";

  // The other viewer watched on all along, and the pipeline went on publishing. (Whether
  // viewers cost it frames is polar-web-bench's question: on a loaded machine the camera's
  // own queue may overflow whatever the viewers do.)
  std::this_thread::sleep_for(1500ms);
  EXPECT_GT(good_parts.load(), good_at_drop) << "the reading viewer got pictures after the drop";
  EXPECT_GT(good_at_drop, 3) << "the reading viewer got pictures while the other stalled";
  stop = true;
  good.join();
  const auto end = wait_status(ep.control, [](const v1::StatusReply &s) { return s.http().viewers() == 0; }, 10s);
  EXPECT_EQ(end.http().viewers(), 0u);
  EXPECT_EQ(end.http().viewers_total(), 2u);
  EXPECT_GT(end.frames_published(), after.frames_published());
  EXPECT_EQ(end.drops().publish_errors(), 0u);
}

TEST_F(LiveViewTest, PageStatusPixelSnapshotAndTheViewerLimit) {
  const std::string serial = test::unique_serial("PL", "P");
  start_camera(serial);
  const auto ep = start_daemon_with_http(write_config(serial, "[http]\nendpoint = 127.0.0.1:0\nmax_viewers = 2\n"));
  ASSERT_TRUE(daemon_ && !ep.http.empty());
  auto streaming = wait_status(ep.control, [](const v1::StatusReply &s) { return s.frames_published() > 2; }, 30s);
  ASSERT_GT(streaming.frames_published(), 2u) << daemon_->output();

  const auto page = get(ep.http + "/");
  EXPECT_EQ(page.status, 200u) << page.error;
  EXPECT_EQ(page.content_type, "text/html; charset=utf-8");
  EXPECT_NE(page.body.find("id=\"live-image\""), std::string::npos);
  EXPECT_NE(page.body.find("stream.mjpg"), std::string::npos) << "the script is inline";
  const auto script = get(ep.http + "/assets/live.js");
  EXPECT_EQ(script.status, 200u);
  EXPECT_EQ(script.content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(get(ep.http + "/assets/nothing.js").status, 404u);

  const auto st = get(ep.http + "/api/status");
  EXPECT_EQ(st.status, 200u);
  EXPECT_EQ(st.content_type, "application/json");
  EXPECT_NE(st.body.find("\"state\":\"CAMERA_STATE_STREAMING\""), std::string::npos) << st.body;
  EXPECT_NE(st.body.find("\"serial\":\"" + serial + "\""), std::string::npos) << st.body;

  // The fixture's camera is 320x256; the view is not downscaled below 1280 pixels.
  const auto pixel = get(ep.http + "/api/pixel?x=319&y=100");
  EXPECT_EQ(pixel.status, 200u) << pixel.body;
  for (const char *field : {"\"x\":319", "\"y\":100", "\"width\":320", "\"height\":256", "\"downscale\":1", "\"s0\":",
                            "\"aolp_deg\":", "\"dolp\":", "\"frame_id\":"})
    EXPECT_NE(pixel.body.find(field), std::string::npos) << field << " in " << pixel.body;
  const auto outside = get(ep.http + "/api/pixel?x=320&y=100");
  EXPECT_EQ(outside.status, 400u);
  EXPECT_NE(outside.body.find("x = 320 is outside 0..319"), std::string::npos) << outside.body;
  const auto not_number = get(ep.http + "/api/pixel?x=1&y=a");
  EXPECT_EQ(not_number.status, 400u);
  EXPECT_NE(not_number.body.find("y = 'a'"), std::string::npos) << not_number.body;
  EXPECT_EQ(get(ep.http + "/api/pixel?x=1").status, 400u);

  const auto zip = get(ep.http + "/snapshot.zip");
  ASSERT_EQ(zip.status, 200u) << zip.body << zip.error;
  EXPECT_EQ(zip.content_type, "application/zip");
  EXPECT_EQ(zip.disposition.rfind("attachment; filename=\"polard-" + serial + "-", 0), 0u) << zip.disposition;
  EXPECT_EQ(zip.body.rfind("PK", 0), 0u);
  for (const char *name : {"/raw.png", "/intensity.tiff", "/aolp.tiff", "/dolp.tiff", "/composite.png", "/metadata.json"})
    EXPECT_NE(zip.body.find(name), std::string::npos) << name;
  for (const char *name : {"/validity.png", "/aolp_sigma.tiff"}) // not computed by this config
    EXPECT_EQ(zip.body.find(name), std::string::npos) << name;

  // max_viewers = 2: the third stream is refused while two are open.
  const int port = port_of(ep.http);
  StreamClient one(port, "/stream.mjpg"), two(port, "/stream.mjpg?view=dolp");
  ASSERT_TRUE(one.read_until("--polard-frame", 2, 15s)) << one.head();
  ASSERT_TRUE(two.read_until("--polard-frame", 2, 15s)) << two.head();
  const auto third = get(ep.http + "/stream.mjpg?view=aolp");
  EXPECT_EQ(third.status, 503u) << third.body;
  EXPECT_NE(third.body.find("max_viewers = 2"), std::string::npos) << third.body;
  EXPECT_EQ(get(ep.http + "/stream.mjpg?view=polar").status, 400u);

  const auto s = status(ep.control);
  EXPECT_EQ(s.http().viewers(), 2u);
  EXPECT_EQ(s.http().viewers_refused(), 1u);
  EXPECT_EQ(s.http().snapshots(), 1u);
  EXPECT_GE(s.http().pictures_sent(), 4u);
  EXPECT_GE(s.http().pictures_encoded(), 2u);
}

TEST_F(LiveViewTest, SnapshotZipHoldsTheConfidencePlanesPolardComputes) {
  const std::string serial = test::unique_serial("PL", "C");
  start_camera(serial);
  const auto ep = start_daemon_with_http(
      write_config(serial, "[http]\nendpoint = 127.0.0.1:0\n", "intensity,aolp,dolp,raw,validity,aolp_sigma"));
  ASSERT_TRUE(daemon_ && !ep.http.empty());
  auto streaming = wait_status(ep.control, [](const v1::StatusReply &s) { return s.frames_published() > 2; }, 30s);
  ASSERT_GT(streaming.frames_published(), 2u) << daemon_->output();
  const auto zip = get(ep.http + "/snapshot.zip");
  ASSERT_EQ(zip.status, 200u) << zip.body << zip.error;
  for (const char *name : {"/raw.png", "/intensity.tiff", "/validity.png", "/aolp_sigma.tiff", "/metadata.json"})
    EXPECT_NE(zip.body.find(name), std::string::npos) << name;
}

} // namespace
} // namespace polar
