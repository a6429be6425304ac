// FramePublisher with real ZeroMQ sockets (tcp://127.0.0.1:* read back, and inproc where
// a test needs to see ZeroMQ's own buffers): multipart layout, header fields, planes that
// decode to the source values per dtype, per-topic sequence numbers from 1, zero-copy
// parts, and a subscriber that stops reading neither blocks the publisher nor makes
// memory grow, while another subscriber still gets every message.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "publish/frame_publisher.h"
#include "random_frames.h"
#include "zmq_receive.h"

namespace {

using namespace polar;
using namespace polar::publish;
using namespace std::chrono_literals;
using test::receive;

constexpr double kPi = std::numbers::pi;

zmq::socket_t subscriber(zmq::context_t &ctx, const std::string &endpoint, const std::string &prefix) {
  zmq::socket_t sub(ctx, zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  sub.set(zmq::sockopt::rcvhwm, 100000);
  sub.connect(endpoint);
  sub.set(zmq::sockopt::subscribe, prefix);
  // An inproc connection and its subscription are in the PUB socket's command queue at
  // once, but a sending socket looks at its commands at most about once per millisecond
  // (libzmq throttles it), so give the next send a chance to see them.
  std::this_thread::sleep_for(10ms);
  return sub;
}

// Counts PolarPlanes alive, to see how many frames ZeroMQ still holds.
std::atomic<int> g_live_frames{0};

// Physical, reproducible planes and a 12-bit raw mosaic.
PublishedFrame make_frame(int w, int h, unsigned seed, bool counted = false) {
  std::mt19937 rng(seed);
  PolarPlanes *p = new PolarPlanes;
  test::fill_physical_planes(*p, w, h, rng);
  PublishedFrame f;
  if (counted) {
    ++g_live_frames;
    f.source.planes = std::shared_ptr<const PolarPlanes>(p, [](const PolarPlanes *q) {
      delete q;
      --g_live_frames;
    });
  } else {
    f.source.planes = std::shared_ptr<const PolarPlanes>(p);
  }
  auto raw = std::make_shared<ImageF>(w, h);
  test::fill_random_codes(*raw, 12, rng);
  f.source.raw = raw;
  f.source.pixel_bits = 12;
  f.header.set_camera_vendor("TestVendor");
  f.header.set_camera_model("IMX250MZR-fake");
  f.header.set_frame_id(65400 + seed);
  f.header.set_timestamp_ns(1'000'000ull * seed);
  f.header.set_host_timestamp_ns(1'700'000'000'000'000'000ull + seed);
  f.header.set_exposure_us(1234.5);
  f.header.set_pixel_format("Mono12p");
  f.header.set_pixel_bits(12);
  f.header.mutable_roi()->set_width(std::uint32_t(w));
  f.header.mutable_roi()->set_height(std::uint32_t(h));
  f.header.mutable_drops()->set_queue_full(3);
  f.arrival = std::chrono::steady_clock::now();
  return f;
}

PublishConfig config(std::vector<std::string> endpoints, std::vector<std::string> planes, PlaneDtype dtype,
                     int preview = 0, int hwm = 1000) {
  PublishConfig c;
  c.endpoints = std::move(endpoints);
  c.planes = std::move(planes);
  c.dtype = dtype;
  c.preview_downscale = preview;
  c.send_hwm = hwm;
  return c;
}

const std::vector<std::string> kAllPlanes = {"intensity", "aolp", "dolp", "s1", "s2", "raw"};

const ImageF &image_of(const PolarPlanes &p, const ImageF *raw, v1::PlaneKind kind) {
  switch (kind) {
  case v1::PLANE_KIND_INTENSITY: return p.s0;
  case v1::PLANE_KIND_AOLP: return p.aolp;
  case v1::PLANE_KIND_DOLP: return p.dolp;
  case v1::PLANE_KIND_S1: return p.s1;
  case v1::PLANE_KIND_S2: return p.s2;
  default: return *raw;
  }
}

double angle_distance(double a, double b) {
  double d = std::fmod(std::abs(a - b), kPi);
  return std::min(d, kPi - d);
}

// Checks one plane part against its source image: F32 bit-exact, integers within half a step.
void expect_plane_matches(const v1::PlaneDescriptor &d, const zmq::message_t &part, const ImageF &truth,
                          PlaneDtype dtype) {
  SCOPED_TRACE(v1::PlaneKind_Name(d.kind()));
  ASSERT_EQ(d.width(), std::uint32_t(truth.width()));
  ASSERT_EQ(d.height(), std::uint32_t(truth.height()));
  ASSERT_EQ(d.byte_size(), truth.size() * dtype_bytes(dtype));
  ASSERT_EQ(part.size(), d.byte_size());
  ASSERT_EQ(d.dtype(), wire_dtype(dtype));
  ASSERT_NE(d.scale(), 0.0);
  const auto *bytes = part.data<unsigned char>();
  if (dtype == PlaneDtype::F32) {
    EXPECT_EQ(d.scale(), 1.0);
    EXPECT_EQ(d.offset(), 0.0);
    EXPECT_EQ(std::memcmp(bytes, truth.data(), truth.bytes()), 0) << "F32 planes must arrive bit-exact";
    return;
  }
  for (std::size_t i = 0; i < truth.size(); ++i) {
    double stored;
    if (dtype == PlaneDtype::U16) {
      std::uint16_t u;
      std::memcpy(&u, bytes + 2 * i, 2);
      stored = u;
    } else {
      stored = bytes[i];
    }
    const double value = stored * d.scale() + d.offset(), t = truth.data()[i];
    const double err = d.kind() == v1::PLANE_KIND_AOLP ? angle_distance(value, t) : std::abs(value - t);
    ASSERT_LE(err, d.scale() * 0.5 * (1 + 1e-9)) << "pixel " << i;
  }
}

struct Message {
  std::string topic;
  v1::FrameHeader header;
  std::vector<zmq::message_t> planes;
};

std::optional<Message> receive_message(zmq::socket_t &sub, std::chrono::milliseconds timeout) {
  auto parts = receive(sub, timeout);
  if (!parts)
    return std::nullopt;
  EXPECT_GE(parts->size(), 3u);
  if (parts->size() < 2)
    return std::nullopt;
  Message m;
  m.topic = (*parts)[0].to_string();
  EXPECT_TRUE(m.header.ParseFromArray((*parts)[1].data(), int((*parts)[1].size())));
  for (std::size_t i = 2; i < parts->size(); ++i)
    m.planes.push_back(std::move((*parts)[i]));
  EXPECT_EQ(m.planes.size(), std::size_t(m.header.planes_size())) << "one part per plane descriptor";
  return m;
}

// Publishes throw-away frames until `sub` has one (ZeroMQ's slow-joiner effect), then
// drains it. Returns the last sequence it saw per topic.
std::map<std::string, std::uint64_t> warm_up(FramePublisher &pub, zmq::socket_t &sub) {
  std::map<std::string, std::uint64_t> last;
  for (int i = 0; i < 200 && last.empty(); ++i) {
    EXPECT_TRUE(pub.publish(make_frame(8, 6, 999)).ok());
    while (auto m = receive_message(sub, 25ms))
      last[m->topic] = m->header.sequence();
  }
  while (auto m = receive_message(sub, 200ms))
    last[m->topic] = m->header.sequence();
  EXPECT_FALSE(last.empty()) << "the subscriber never received anything";
  return last;
}

class FramePublisherTest : public ::testing::Test {
protected:
  zmq::context_t ctx;
};

TEST_F(FramePublisherTest, RejectsBadConfigNamingTheProblem) {
  struct Case {
    PublishConfig config;
    std::string serial;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {config({"tcp://127.0.0.1:*"}, {"intensity"}, PlaneDtype::F32), "", "serial"},
      {config({"tcp://127.0.0.1:*"}, {"intensity"}, PlaneDtype::F32), "12/34", "'12/34'"},
      {config({}, {"intensity"}, PlaneDtype::F32), "S", "endpoint"},
      {config({"tcp://nowhere.invalid:1"}, {"intensity"}, PlaneDtype::F32), "S", "tcp://nowhere.invalid:1"},
      {config({"bogus://x"}, {"intensity"}, PlaneDtype::F32), "S", "bogus://x"},
      {config({"tcp://127.0.0.1:*"}, {}, PlaneDtype::F32), "S", "planes"},
      {config({"tcp://127.0.0.1:*"}, {"intensity", "phase"}, PlaneDtype::F32), "S", "'phase'"},
      {config({"tcp://127.0.0.1:*"}, {"dolp", "dolp"}, PlaneDtype::F32), "S", "twice"},
      {config({"tcp://127.0.0.1:*"}, {"dolp"}, PlaneDtype::F32, 3), "S", "preview_downscale=3"},
      {config({"tcp://127.0.0.1:*"}, {"dolp"}, PlaneDtype::F32, 0, 0), "S", "send_hwm=0"},
  };
  for (const auto &c : cases) {
    auto pub = FramePublisher::create(ctx, c.config, c.serial);
    ASSERT_FALSE(pub.ok()) << c.expect;
    EXPECT_NE(pub.message().find(c.expect), std::string::npos) << pub.message();
  }
}

TEST_F(FramePublisherTest, BindsEveryEndpointAndReportsEphemeralPorts) {
  auto pub = FramePublisher::create(
      ctx, config({"tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "inproc://publisher-endpoints"}, {"dolp"}, PlaneDtype::F32, 4),
      "SN42");
  ASSERT_TRUE(pub.ok()) << pub.message();
  const auto &eps = (*pub)->endpoints();
  ASSERT_EQ(eps.size(), 3u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(eps[i].rfind("tcp://127.0.0.1:", 0), 0u) << eps[i];
    const int port = std::stoi(eps[i].substr(std::strlen("tcp://127.0.0.1:")));
    EXPECT_GT(port, 0) << eps[i];
  }
  EXPECT_NE(eps[0], eps[1]);
  EXPECT_EQ(eps[2], "inproc://publisher-endpoints");
  EXPECT_EQ((*pub)->topics(), (std::vector<std::string>{"SN42/polar", "SN42/preview"}));
  EXPECT_GT((*pub)->start_ns(), 1'600'000'000'000'000'000ull);

  // The same port again is an error that names the endpoint.
  auto again = FramePublisher::create(ctx, config({eps[0]}, {"dolp"}, PlaneDtype::F32), "SN42");
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.message().find(eps[0]), std::string::npos) << again.message();
}

TEST_F(FramePublisherTest, SequenceStartsAtOneAndCountsEachTopic) {
  // inproc: the subscription is in place before the first send, so nothing is missed.
  auto pub = FramePublisher::create(ctx, config({"tcp://127.0.0.1:*", "inproc://publisher-seq"}, {"intensity", "raw"},
                                                PlaneDtype::U16, 2),
                                    "SER1");
  ASSERT_TRUE(pub.ok()) << pub.message();
  auto sub = subscriber(ctx, "inproc://publisher-seq", "SER1/");
  // A subscriber of another camera whose serial shares the prefix sees nothing.
  auto other = subscriber(ctx, "inproc://publisher-seq", "SER10/");
  for (unsigned i = 1; i <= 10; ++i)
    ASSERT_TRUE((*pub)->publish(make_frame(6, 4, i)).ok());

  std::map<std::string, std::vector<std::uint64_t>> seqs;
  for (int i = 0; i < 20; ++i) {
    auto m = receive_message(sub, 2000ms);
    ASSERT_TRUE(m.has_value()) << "message " << i;
    seqs[m->topic].push_back(m->header.sequence());
    EXPECT_EQ(m->header.publisher_start_ns(), (*pub)->start_ns());
    EXPECT_EQ(m->header.camera_serial(), "SER1");
    EXPECT_EQ(m->header.frame_id(), 65400 + (m->header.sequence()));
    if (m->topic == "SER1/preview") {
      EXPECT_EQ(m->header.decimation(), 2u);
      ASSERT_EQ(m->header.planes_size(), 1) << "RAW is not previewed";
      EXPECT_EQ(m->header.planes(0).kind(), v1::PLANE_KIND_INTENSITY);
      EXPECT_EQ(m->header.planes(0).width(), 3u);
      EXPECT_EQ(m->header.planes(0).height(), 2u);
      EXPECT_EQ(m->header.roi().width(), 6u) << "roi stays the sensor window";
    } else {
      EXPECT_EQ(m->topic, "SER1/polar");
      EXPECT_EQ(m->header.decimation(), 1u);
    }
  }
  const std::vector<std::uint64_t> expected = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_EQ(seqs["SER1/polar"], expected);
  EXPECT_EQ(seqs["SER1/preview"], expected);
  EXPECT_FALSE(receive(other, 100ms).has_value());
  const auto c = (*pub)->counters();
  EXPECT_EQ(c.messages, 10u);
  EXPECT_EQ(c.preview_messages, 10u);
  EXPECT_EQ(c.publish_errors, 0u);
}

class PublishedPlanes : public FramePublisherTest, public ::testing::WithParamInterface<PlaneDtype> {};

TEST_P(PublishedPlanes, DecodeToTheSourceValuesOverTcp) {
  const PlaneDtype dtype = GetParam();
  auto pub = FramePublisher::create(ctx, config({"tcp://127.0.0.1:*"}, kAllPlanes, dtype, 2), "CAM7");
  ASSERT_TRUE(pub.ok()) << pub.message();
  auto sub = subscriber(ctx, (*pub)->endpoints()[0], "CAM7/");
  auto last = warm_up(**pub, sub);

  for (unsigned seed = 1; seed <= 4; ++seed) {
    const int w = 21 + int(seed), h = 9 + 2 * int(seed);
    PublishedFrame frame = make_frame(w, h, seed);
    ASSERT_TRUE((*pub)->publish(frame).ok());
    const auto preview = downscale_planes(*frame.source.planes, 2);
    ASSERT_TRUE(preview.ok());
    for (int n = 0; n < 2; ++n) {
      auto m = receive_message(sub, 3000ms);
      ASSERT_TRUE(m.has_value()) << "seed " << seed;
      const bool is_preview = m->topic == "CAM7/preview";
      ASSERT_TRUE(is_preview || m->topic == "CAM7/polar") << m->topic;
      EXPECT_EQ(m->header.sequence(), last[m->topic] + 1) << m->topic;
      last[m->topic] = m->header.sequence();
      const auto &h_ = m->header;
      EXPECT_EQ(h_.camera_serial(), "CAM7");
      EXPECT_EQ(h_.camera_vendor(), "TestVendor");
      EXPECT_EQ(h_.frame_id(), 65400u + seed);
      EXPECT_EQ(h_.timestamp_ns(), 1'000'000ull * seed);
      EXPECT_EQ(h_.host_timestamp_ns(), frame.header.host_timestamp_ns());
      EXPECT_EQ(h_.pixel_format(), "Mono12p");
      EXPECT_EQ(h_.drops().queue_full(), 3u) << "the pipeline's counters pass through";
      EXPECT_GT(h_.processing_latency_ns(), 0u);
      EXPECT_LT(h_.processing_latency_ns(), 60'000'000'000ull);
      if (!is_preview) {
        ASSERT_EQ(h_.planes_size(), 6);
        const v1::PlaneKind order[] = {v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP, v1::PLANE_KIND_DOLP,
                                       v1::PLANE_KIND_S1,        v1::PLANE_KIND_S2,   v1::PLANE_KIND_RAW};
        for (int i = 0; i < 6; ++i) {
          EXPECT_EQ(h_.planes(i).kind(), order[i]);
          const auto s = plane_scale(order[i], dtype, 12);
          EXPECT_EQ(h_.planes(i).scale(), s.scale);
          EXPECT_EQ(h_.planes(i).offset(), s.offset);
          expect_plane_matches(h_.planes(i), m->planes[std::size_t(i)],
                               image_of(*frame.source.planes, frame.source.raw.get(), order[i]), dtype);
        }
      } else {
        EXPECT_EQ(h_.decimation(), 2u);
        ASSERT_EQ(h_.planes_size(), 5);
        for (int i = 0; i < 5; ++i)
          expect_plane_matches(h_.planes(i), m->planes[std::size_t(i)],
                               image_of(*preview, nullptr, h_.planes(i).kind()), dtype);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Dtypes, PublishedPlanes, ::testing::Values(PlaneDtype::F32, PlaneDtype::U16, PlaneDtype::U8),
                         [](const auto &info) {
                           return std::string(info.param == PlaneDtype::F32   ? "f32"
                                              : info.param == PlaneDtype::U16 ? "u16"
                                                                              : "u8");
                         });

TEST_F(FramePublisherTest, F32PlanesAreSentWithoutCopies) {
  auto pub = FramePublisher::create(ctx, config({"inproc://publisher-zero-copy"}, {"intensity", "dolp"},
                                                PlaneDtype::F32),
                                    "ZC");
  ASSERT_TRUE(pub.ok()) << pub.message();
  {
    // No subscriber: ZeroMQ drops the message at once and releases the frame.
    PublishedFrame frame = make_frame(64, 32, 1);
    ASSERT_TRUE((*pub)->publish(frame).ok());
    EXPECT_EQ(frame.source.planes.use_count(), 1);
  }
  auto sub = subscriber(ctx, "inproc://publisher-zero-copy", "ZC/");
  PublishedFrame frame = make_frame(64, 32, 2);
  const void *s0 = frame.source.planes->s0.data();
  const void *dolp = frame.source.planes->dolp.data();
  ASSERT_TRUE((*pub)->publish(frame).ok());
  {
    auto m = receive_message(sub, 2000ms);
    ASSERT_TRUE(m.has_value());
    // inproc hands over ZeroMQ's message content itself: the part IS the frame's buffer.
    EXPECT_EQ(m->planes[0].data(), s0);
    EXPECT_EQ(m->planes[1].data(), dolp);
    EXPECT_GT(frame.source.planes.use_count(), 1) << "the parts hold the frame";
  }
  EXPECT_EQ(frame.source.planes.use_count(), 1) << "released once ZeroMQ is done with the parts";
}

TEST_F(FramePublisherTest, OversizedOrUnencodableFramesAreCountedAndUseNoSequence) {
  PublisherOptions options;
  options.max_message_bytes = 4 * 16 * 16;
  auto pub = FramePublisher::create(ctx, config({"inproc://publisher-errors"}, {"intensity", "raw"}, PlaneDtype::F32),
                                    "ERR", options);
  ASSERT_TRUE(pub.ok()) << pub.message();
  auto sub = subscriber(ctx, "inproc://publisher-errors", "ERR/");

  Status too_big = (*pub)->publish(make_frame(16, 16, 1)); // two planes of 1 KiB, limit 1 KiB
  ASSERT_FALSE(too_big.ok());
  EXPECT_NE(too_big.message().find("exceeds the limit"), std::string::npos) << too_big.message();

  PublishedFrame no_raw = make_frame(8, 8, 2);
  no_raw.source.raw.reset();
  Status missing = (*pub)->publish(no_raw);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("'raw'"), std::string::npos) << missing.message();

  ASSERT_TRUE((*pub)->publish(make_frame(8, 4, 3)).ok());
  auto m = receive_message(sub, 2000ms);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->header.sequence(), 1u) << "failed frames use no sequence number";
  EXPECT_EQ(m->header.drops().publish_errors(), 2u);
  EXPECT_FALSE(receive(sub, 100ms).has_value());
  const auto c = (*pub)->counters();
  EXPECT_EQ(c.messages, 1u);
  EXPECT_EQ(c.publish_errors, 2u);
  EXPECT_EQ(c.bytes, 2u * 8 * 4 * 4);
}

TEST_F(FramePublisherTest, StalledSubscriberNeitherBlocksNorGrowsMemoryAndOthersGetEverything) {
  constexpr int kHwm = 4;
  constexpr int kFrames = 120;
  auto pub = FramePublisher::create(ctx, config({"tcp://127.0.0.1:*"}, {"intensity", "aolp", "dolp"},
                                                PlaneDtype::F32, 0, kHwm),
                                    "SLOW");
  ASSERT_TRUE(pub.ok()) << pub.message();
  const std::string endpoint = (*pub)->endpoints()[0];

  zmq::socket_t stalled(ctx, zmq::socket_type::sub);
  stalled.set(zmq::sockopt::linger, 0);
  stalled.set(zmq::sockopt::rcvhwm, 1);
  stalled.set(zmq::sockopt::rcvbuf, 4096); // little kernel buffering: back-pressure comes soon
  stalled.connect(endpoint);
  stalled.set(zmq::sockopt::subscribe, "SLOW/");
  auto fast = subscriber(ctx, endpoint, "SLOW/");
  warm_up(**pub, stalled);
  auto last = warm_up(**pub, fast);
  std::uint64_t expect_seq = last["SLOW/polar"] + 1;

  // From here on `stalled` never reads. Each frame is 3 x 256 KiB.
  const int base_live = g_live_frames.load();
  int max_live = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE((*pub)->publish(make_frame(256, 256, unsigned(i), true)).ok());
    max_live = std::max(max_live, g_live_frames.load() - base_live);
    auto m = receive_message(fast, 5000ms);
    ASSERT_TRUE(m.has_value()) << "the reading subscriber lost message " << i;
    ASSERT_EQ(m->header.sequence(), expect_seq++) << "the reading subscriber must see every message";
    ASSERT_EQ(m->planes.size(), 3u);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 60.0) << "publishing must not wait for the stalled subscriber";
  // Frames are held by ZeroMQ only while queued for a subscriber: at most the HWM for the
  // stalled one plus the message its connection is writing (and one in flight to `fast`).
  EXPECT_LE(max_live, kHwm + 3) << "memory must stay bounded by SNDHWM";

  int stalled_got = 0;
  while (receive(stalled, 300ms))
    ++stalled_got;
  EXPECT_LT(stalled_got, kFrames) << "the stalled subscriber should have lost messages at the HWM";
  EXPECT_EQ((*pub)->counters().publish_errors, 0u) << "HWM drops are not publisher errors";
}

} // namespace
