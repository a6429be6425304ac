// The cost of CURVE on polard's stream: the real FramePublisher (NULL, then CURVE with the
// real ZAP authenticator) sends full frames to a real SUB subscriber over tcp loopback, and
// the frames/s and MB/s the subscriber receives are printed side by side with their ratio.
//
//   polar-publish-security-bench [--rounds R] [--frames N] [--width W --height H] [--window K]
//
// Default: 1224x1024 (the IMX250MZR's demosaiced planes at half resolution), F32 intensity,
// aolp and dolp (15 MB a frame), 5 rounds of 30 frames each, medians. The publisher keeps at
// most K frames (default 2, below the socket's send_hwm of 4) ahead of what the subscriber
// has received, so nothing is dropped and what is measured is sending + encrypting +
// decrypting, pipelined as on a live stream. Both ends share this machine's cores; the
// subscriber has a ZeroMQ context of its own, as a remote client would. NULL and CURVE
// rounds alternate, so that the load of a shared machine falls on both alike.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "config/daemon_config.h"
#include "core/polar_planes.h"
#include "polar/v1/frame.pb.h"
#include "publish/frame_publisher.h"
#include "security/authorized_keys.h"
#include "security/curve_keys.h"
#include "security/zap_authenticator.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct Options {
  int rounds = 5, frames = 30, width = 1224, height = 1024, window = 2;
};

struct Round {
  double fps = 0, mb_per_s = 0;
};

struct Figures {
  std::vector<Round> rounds;
  std::uint64_t gaps = 0; // sequence numbers the subscriber never saw (must stay 0)
};

int parse_int(const char *flag, const char *text, int min, int max) {
  char *end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (!*text || *end || v < min || v > max) {
    std::fprintf(stderr, "polar-publish-security-bench: %s '%s' is not an integer in [%d, %d]\n", flag, text, min,
                 max);
    std::exit(2);
  }
  return int(v);
}

Options parse_options(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "polar-publish-security-bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--rounds")
      o.rounds = parse_int("--rounds", next(), 1, 1000);
    else if (a == "--frames")
      o.frames = parse_int("--frames", next(), 1, 100000);
    else if (a == "--width")
      o.width = parse_int("--width", next(), 2, 8192);
    else if (a == "--height")
      o.height = parse_int("--height", next(), 2, 8192);
    else if (a == "--window")
      o.window = parse_int("--window", next(), 1, 3);
    else {
      std::fprintf(stderr,
                   "usage: polar-publish-security-bench [--rounds R] [--frames N] [--width W --height H] "
                   "[--window K (1-3)]\nunknown option '%s'\n",
                   a.c_str());
      std::exit(2);
    }
  }
  return o;
}

// Planes of uniform noise (fixed seed): CURVE's cost does not depend on the bytes, and
// nothing here compresses.
std::shared_ptr<const polar::PolarPlanes> noise_planes(int width, int height) {
  auto planes = std::make_shared<polar::PolarPlanes>();
  planes->resize(width, height);
  std::mt19937 rng(15);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (polar::ImageF *p : {&planes->s0, &planes->s1, &planes->s2, &planes->aolp, &planes->dolp})
    for (std::size_t i = 0; i < p->size(); ++i)
      p->data()[i] = u(rng);
  return planes;
}

[[noreturn]] void fail(const std::string &what) {
  std::fprintf(stderr, "polar-publish-security-bench: %s\n", what.c_str());
  std::exit(1);
}

// One publisher (NULL or CURVE) with its subscriber, joined and warmed up, ready for rounds.
class Link {
public:
  Link(bool curve, std::shared_ptr<const polar::PolarPlanes> planes) : curve_(curve) {
    const auto server_keys = polar::security::generate_key_pair();
    const auto client_keys = polar::security::generate_key_pair();
    if (!server_keys.ok() || !client_keys.ok())
      fail("no CURVE keys: " + server_keys.message() + client_keys.message());
    polar::publish::PublisherOptions options;
    if (curve) {
      polar::security::AuthorizedKeys keys;
      if (auto s = keys.add({client_keys->public_z85, polar::security::Role::Subscribe, "bench", "bench"}); !s.ok())
        fail(s.message());
      auto started = polar::security::ZapAuthenticator::start(context_, std::move(keys));
      if (!started.ok())
        fail(started.message());
      authenticator_ = std::move(*started);
      options.security = polar::publish::PublishSecurity{*server_keys, authenticator_.get()};
    }
    polar::PublishConfig config;
    config.endpoints = {"tcp://127.0.0.1:*"};
    config.planes = {"intensity", "aolp", "dolp"};
    config.dtype = polar::PlaneDtype::F32;
    config.send_hwm = 4;
    auto publisher = polar::publish::FramePublisher::create(context_, config, "BENCH", options);
    if (!publisher.ok())
      fail(publisher.message());
    publisher_ = std::move(*publisher);

    sub_.set(zmq::sockopt::linger, 0);
    sub_.set(zmq::sockopt::rcvhwm, 4);
    sub_.set(zmq::sockopt::subscribe, "BENCH/polar");
    if (curve) {
      sub_.set(zmq::sockopt::curve_serverkey, server_keys->public_z85);
      sub_.set(zmq::sockopt::curve_publickey, client_keys->public_z85);
      sub_.set(zmq::sockopt::curve_secretkey, client_keys->secret_z85);
    }
    sub_.connect(publisher_->endpoints().front());
    receiver_ = std::thread([this] { receive(); });
    frame_.source.planes = std::move(planes);
    frame_.header.set_camera_serial("BENCH");
    warm_up();
  }
  ~Link() {
    stop_ = true;
    receiver_.join();
  }
  Link(const Link &) = delete;
  Link &operator=(const Link &) = delete;

  // `frames` frames with at most `window` in flight, timed from the first send to the last arrival.
  Round round(int frames, int window, double frame_mb) {
    const std::uint64_t base = received_, sent_at_start = sent_;
    const auto t0 = Clock::now();
    while (sent_ - sent_at_start < std::uint64_t(frames)) {
      while (sent_ - lost_before_joining_ - received_ >= std::uint64_t(window)) // no drops at the HWM
        check_progress(t0);
      send_one();
    }
    while (received_ - base < std::uint64_t(frames))
      check_progress(t0);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    return {frames / s, frames * frame_mb / s};
  }
  std::uint64_t gaps() const { return gaps_; }

private:
  // Between checks the caller spins; a round that stalls (a frame lost despite the window,
  // the subscriber gone) ends the bench with the counts instead of spinning for ever.
  void check_progress(Clock::time_point round_start) {
    if (subscriber_failed_)
      fail(std::string(curve_ ? "CURVE" : "NULL") + " subscriber got a malformed message");
    if (Clock::now() - round_start > 120s)
      fail(std::string(curve_ ? "CURVE" : "NULL") + " round stalled: sent " + std::to_string(sent_) + ", received " +
           std::to_string(received_) + ", lost before joining " + std::to_string(lost_before_joining_) + ", gaps " +
           std::to_string(gaps_));
    std::this_thread::yield();
  }
  void receive() {
    while (!stop_) {
      zmq::pollitem_t item{sub_.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, 50ms) <= 0)
        continue;
      std::vector<zmq::message_t> parts;
      polar::v1::FrameHeader header;
      if (!zmq::recv_multipart(sub_, std::back_inserter(parts)) || parts.size() != 5 ||
          !header.ParseFromArray(parts[1].data(), int(parts[1].size()))) {
        subscriber_failed_ = true;
        return;
      }
      const std::uint64_t previous = last_sequence_.exchange(header.sequence());
      if (previous != 0 && header.sequence() > previous + 1)
        gaps_ += header.sequence() - previous - 1;
      ++received_;
    }
  }
  void send_one() {
    frame_.header.set_frame_id(sent_ + 1);
    if (auto s = publisher_->publish(frame_); !s.ok())
      fail(s.message());
    ++sent_;
  }
  bool wait_for(std::uint64_t count, std::chrono::milliseconds patience) {
    const auto until = Clock::now() + patience;
    while (received_ < count && Clock::now() < until && !subscriber_failed_)
      std::this_thread::sleep_for(1ms);
    return received_ >= count;
  }
  // One frame at a time until one arrives (PUB drops what it sends before the subscription
  // reaches it), then 3 more in lockstep (by sequence). Frames dropped before joining are
  // left out of the window (lost_before_joining_) and of the gaps.
  void warm_up() {
    const auto joined_by = Clock::now() + 20s;
    while (received_ == 0) {
      if (Clock::now() > joined_by || subscriber_failed_)
        fail(std::string(curve_ ? "CURVE" : "NULL") + " subscriber received nothing in 20 s");
      send_one();
      wait_for(1, 200ms);
    }
    // The publisher numbers every frame it sends (1, 2, ...): once the subscriber has seen the
    // sequence of the last one sent, every earlier frame has arrived or was dropped.
    for (int i = 0; i < 3; ++i) {
      send_one();
      const auto until = Clock::now() + 30s;
      while (last_sequence_ < sent_ && !subscriber_failed_)
        if (Clock::now() > until)
          fail("a warm-up frame did not arrive within 30 s");
        else
          std::this_thread::sleep_for(1ms);
    }
    lost_before_joining_ = sent_ - received_;
    gaps_ = 0;
  }

  bool curve_;
  zmq::context_t context_{1};
  std::unique_ptr<polar::security::ZapAuthenticator> authenticator_; // outlives the publisher's socket
  std::unique_ptr<polar::publish::FramePublisher> publisher_;
  zmq::context_t client_context_{1}; // the subscriber's own, as a remote client's
  zmq::socket_t sub_{client_context_, zmq::socket_type::sub};
  std::thread receiver_;
  polar::publish::PublishedFrame frame_;
  std::uint64_t sent_ = 0, lost_before_joining_ = 0;
  std::atomic<std::uint64_t> received_{0}, last_sequence_{0}, gaps_{0};
  std::atomic<bool> stop_{false}, subscriber_failed_{false};
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

} // namespace

int main(int argc, char **argv) {
  const Options o = parse_options(argc, argv);
  const auto planes = noise_planes(o.width, o.height);
  const double frame_mb = double(o.width) * o.height * 4 * 3 / 1e6;
  std::printf("FramePublisher -> SUB over tcp://127.0.0.1, %dx%d F32 intensity+aolp+dolp (%.1f MB a frame),\n"
              "%d rounds of %d frames, at most %d frame(s) in flight; libzmq %d.%d.%d\n\n",
              o.width, o.height, frame_mb, o.rounds, o.frames, o.window, ZMQ_VERSION_MAJOR, ZMQ_VERSION_MINOR,
              ZMQ_VERSION_PATCH);
  // Rounds alternate between the two links, so that a busy moment of this machine falls on both.
  Figures null_figures, curve_figures;
  {
    Link null_link(false, planes), curve_link(true, planes);
    for (int r = 0; r < o.rounds; ++r) {
      null_figures.rounds.push_back(null_link.round(o.frames, o.window, frame_mb));
      curve_figures.rounds.push_back(curve_link.round(o.frames, o.window, frame_mb));
    }
    null_figures.gaps = null_link.gaps();
    curve_figures.gaps = curve_link.gaps();
  }

  auto column = [](const Figures &f, double Round::*field) {
    std::vector<double> v;
    for (const auto &r : f.rounds)
      v.push_back(r.*field);
    return v;
  };
  std::printf("%-8s %14s %14s %14s %14s %6s\n", "", "median fps", "min..max fps", "median MB/s", "min..max MB/s",
              "gaps");
  for (const auto &[name, f] : {std::pair{"NULL", &null_figures}, std::pair{"CURVE", &curve_figures}}) {
    const auto fps = column(*f, &Round::fps), mbs = column(*f, &Round::mb_per_s);
    char fps_range[32], mb_range[32];
    std::snprintf(fps_range, sizeof fps_range, "%.1f..%.1f", *std::min_element(fps.begin(), fps.end()),
                  *std::max_element(fps.begin(), fps.end()));
    std::snprintf(mb_range, sizeof mb_range, "%.0f..%.0f", *std::min_element(mbs.begin(), mbs.end()),
                  *std::max_element(mbs.begin(), mbs.end()));
    std::printf("%-8s %14.1f %14s %14.0f %14s %6llu\n", name, median(fps), fps_range, median(mbs), mb_range,
                static_cast<unsigned long long>(f->gaps));
  }
  const double null_fps = median(column(null_figures, &Round::fps));
  const double curve_fps = median(column(curve_figures, &Round::fps));
  std::printf("\nCURVE/NULL ratio of median fps: %.2f (CURVE costs %.1f ms more per frame)\n", curve_fps / null_fps,
              1000.0 / curve_fps - 1000.0 / null_fps);
  std::printf("10 fps with CURVE: %s (median %.1f fps, %+.0f%% against 10; slowest round %.1f fps)\n",
              curve_fps >= 10.0 ? "kept" : "NOT kept", curve_fps, 100.0 * (curve_fps / 10.0 - 1.0),
              [&] {
                const auto v = column(curve_figures, &Round::fps);
                return *std::min_element(v.begin(), v.end());
              }());
  return 0;
}
