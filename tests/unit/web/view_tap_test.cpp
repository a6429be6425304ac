// The web view's tap on the published frames (web/view_tap.h): pictures only while wanted
// and at most view_fps, the view's downscale, pixel frames, snapshots one at a time, the
// confidence planes in /snapshot.zip when polard's config computes them.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>
#include <vector>

#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_factory.h"
#include "kernels/kernel_set.h"
#include "unzipped_files.h"
#include "web/view_tap.h"

namespace polar::web {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A frame of known planes: S0 = 1, AoLP = 30°, DoLP = 0.5 everywhere, raw codes x+y.
struct TestFrame {
  v1::FrameHeader header;
  publish::PlaneSource source;
};

TestFrame make_frame(int width, int height, std::uint64_t frame_id) {
  auto planes = std::make_shared<PolarPlanes>();
  planes->resize(width, height);
  const float aolp = float(30 * std::numbers::pi / 180);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      planes->s0.at(x, y) = 1.0f;
      planes->aolp.at(x, y) = aolp;
      planes->dolp.at(x, y) = 0.5f;
      planes->s1.at(x, y) = 0.5f * std::cos(2 * aolp);
      planes->s2.at(x, y) = 0.5f * std::sin(2 * aolp);
    }
  auto raw = std::make_shared<ImageF>(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      raw->at(x, y) = float((x + y) % 4096) / 4095.0f;
  TestFrame f;
  f.header.set_camera_serial("TAP1");
  f.header.set_frame_id(frame_id);
  f.header.mutable_roi()->set_width(std::uint32_t(width));
  f.header.mutable_roi()->set_height(std::uint32_t(height));
  f.source.planes = planes;
  f.source.raw = raw;
  f.source.pixel_bits = 12;
  return f;
}

HttpConfig config(double fps = 10, int downscale = 0) {
  HttpConfig c;
  c.endpoint = "127.0.0.1:0";
  c.view_fps = fps;
  c.view_downscale = downscale;
  return c;
}

// Pictures the sink got, with a wait.
struct Pictures {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::shared_ptr<const ViewPicture>> got;
  ViewTap::PictureSink sink() {
    return [this](std::shared_ptr<const ViewPicture> p) {
      std::lock_guard lock(mutex);
      got.push_back(std::move(p));
      cv.notify_all();
    };
  }
  std::size_t wait_for(std::size_t n, std::chrono::milliseconds timeout = 5s) {
    std::unique_lock lock(mutex);
    cv.wait_for(lock, timeout, [&] { return got.size() >= n; });
    return got.size();
  }
};

TEST(ViewTapTest, DownscaleGivesAViewOfAtMost1280Pixels) {
  EXPECT_EQ(view_downscale_for(0, 640), 1);
  EXPECT_EQ(view_downscale_for(0, 1280), 1);
  EXPECT_EQ(view_downscale_for(0, 1281), 2);
  EXPECT_EQ(view_downscale_for(0, 2448), 2);
  EXPECT_EQ(view_downscale_for(0, 4096), 4);
  EXPECT_EQ(view_downscale_for(0, 20000), 8);
  EXPECT_EQ(view_downscale_for(4, 640), 4); // configured: as it is
  EXPECT_EQ(view_downscale_for(1, 4096), 1);
}

TEST(ViewTapTest, ViewFrameIsTheFrameDownscaled) {
  auto f = make_frame(65, 33, 7);
  auto one = make_view_frame(f.header, *f.source.planes, 1);
  ASSERT_TRUE(one.ok()) << one.message();
  EXPECT_EQ(one->planes.s0.width(), 65);
  EXPECT_EQ(one->full_width, 65);
  auto four = make_view_frame(f.header, *f.source.planes, 4);
  ASSERT_TRUE(four.ok()) << four.message();
  EXPECT_EQ(four->planes.s0.width(), 17); // ceil(65 / 4)
  EXPECT_EQ(four->planes.s0.height(), 9);
  EXPECT_EQ(four->factor, 4);
  EXPECT_EQ(four->full_height, 33);
  EXPECT_NEAR(four->planes.dolp.at(3, 3), 0.5, 1e-5);
  EXPECT_NEAR(four->planes.aolp.at(3, 3), 30 * std::numbers::pi / 180, 1e-5);
  PolarPlanes missing = *f.source.planes;
  missing.dolp = ImageF();
  auto bad = make_view_frame(f.header, missing, 2);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("dolp"), std::string::npos) << bad.message();
}

TEST(ViewTapTest, NoPicturesWithoutViewers) {
  HttpCounters counters;
  Pictures pictures;
  ViewTap tap(config(), counters, pictures.sink());
  auto f = make_frame(64, 48, 1);
  for (int i = 0; i < 5; ++i) {
    tap.frame_published(f.header, f.source);
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(pictures.wait_for(1, 300ms), 0u);
  EXPECT_EQ(counters.pictures_encoded.load(), 0u);
  EXPECT_FALSE(tap.latest());
}

TEST(ViewTapTest, PicturesOfViewedViewsAtMostViewFps) {
  HttpCounters counters;
  Pictures pictures;
  ViewTap tap(config(5), counters, pictures.sink()); // 5 pictures a second at most
  tap.add_viewer(views::View::Dolp);
  tap.add_viewer(views::View::Dolp); // two viewers of one view: one picture each time
  const auto start = Clock::now();
  std::uint64_t id = 0;
  while (Clock::now() - start < 1s) { // a 100 Hz camera for one second
    auto f = make_frame(2448 / 8, 2048 / 8, ++id);
    tap.frame_published(f.header, f.source);
    std::this_thread::sleep_for(10ms);
  }
  const auto n = pictures.wait_for(100, 500ms);
  EXPECT_GE(n, 4u);
  EXPECT_LE(n, 7u); // 5/s, the first at once and a quarter interval of slack
  EXPECT_EQ(counters.pictures_encoded.load(), n);
  std::lock_guard lock(pictures.mutex);
  for (const auto &p : pictures.got) {
    EXPECT_EQ(p->view, views::View::Dolp);
    ASSERT_TRUE(p->jpeg);
    ASSERT_GE(p->jpeg->size(), 4u);
    EXPECT_EQ((*p->jpeg)[0], 0xFF); // JPEG SOI
    EXPECT_EQ((*p->jpeg)[1], 0xD8);
  }
  ASSERT_TRUE(tap.latest());
  EXPECT_EQ(tap.latest()->factor, 1); // 306 pixels wide
  tap.remove_viewer(views::View::Dolp);
  tap.remove_viewer(views::View::Dolp);
}

TEST(ViewTapTest, AFrameRequestGetsTheNextFrameOrNullAtItsDeadline) {
  HttpCounters counters;
  Pictures pictures;
  // Declared before the tap: its destructor answers what is still pending.
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::shared_ptr<const ViewFrame>> answers;
  int answered = 0;
  auto done = [&](std::shared_ptr<const ViewFrame> f) {
    std::lock_guard lock(m);
    answers.push_back(std::move(f));
    ++answered;
    cv.notify_all();
  };
  ViewTap tap(config(10, 2), counters, pictures.sink());
  ASSERT_TRUE(tap.request_frame(Clock::now() + 200ms, done));
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 3s, [&] { return answered == 1; }));
    EXPECT_FALSE(answers[0]); // no frame came
  }
  ASSERT_TRUE(tap.request_frame(Clock::now() + 5s, done));
  auto f = make_frame(100, 60, 42);
  tap.frame_published(f.header, f.source);
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 3s, [&] { return answered == 2; }));
    ASSERT_TRUE(answers[1]);
    EXPECT_EQ(answers[1]->header.frame_id(), 42u);
    EXPECT_EQ(answers[1]->factor, 2);
    EXPECT_EQ(answers[1]->planes.s0.width(), 50);
    EXPECT_EQ(answers[1]->full_width, 100);
  }
  EXPECT_EQ(counters.pictures_encoded.load(), 0u); // a frame for a pixel is not a picture
  // Bounded: beyond kMaxFrameRequests pending, refused.
  for (std::size_t i = 0; i < ViewTap::kMaxFrameRequests; ++i)
    EXPECT_TRUE(tap.request_frame(Clock::now() + 10s, done));
  EXPECT_FALSE(tap.request_frame(Clock::now() + 10s, done));
}

TEST(ViewTapTest, SnapshotOfTheNextFrameOneAtATime) {
  HttpCounters counters;
  Pictures pictures;
  std::mutex m;
  std::condition_variable cv;
  std::vector<SnapshotOutcome> outcomes;
  auto done = [&](SnapshotOutcome o) {
    std::lock_guard lock(m);
    outcomes.push_back(std::move(o));
    cv.notify_all();
  };
  ViewTap tap(config(), counters, pictures.sink());
  ASSERT_TRUE(tap.request_snapshot(Clock::now() + 5s, done));
  EXPECT_FALSE(tap.request_snapshot(Clock::now() + 5s, done)) << "a second one while the first waits";
  auto f = make_frame(64, 48, 9);
  tap.frame_published(f.header, f.source);
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 20s, [&] { return outcomes.size() == 1; }));
    const auto &o = outcomes[0];
    ASSERT_EQ(o.kind, SnapshotOutcome::Kind::Made) << o.error;
    EXPECT_EQ(o.file_name, "polard-TAP1-9.zip");
    ASSERT_GT(o.zip.size(), 4u);
    EXPECT_EQ(o.zip[0], 'P');
    EXPECT_EQ(o.zip[1], 'K');
    for (const char *name : {"polard-TAP1-9/raw.png", "polard-TAP1-9/intensity.tiff", "polard-TAP1-9/aolp.tiff",
                             "polard-TAP1-9/dolp.tiff", "polard-TAP1-9/metadata.json"})
      EXPECT_NE(std::string(o.zip.begin(), o.zip.end()).find(name), std::string::npos) << name;
  }
  // Done: the next one may come; without a frame it ends at its deadline.
  ASSERT_TRUE(tap.request_snapshot(Clock::now() + 200ms, done));
  std::unique_lock lock(m);
  ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return outcomes.size() == 2; }));
  EXPECT_EQ(outcomes[1].kind, SnapshotOutcome::Kind::NoFrame);
  EXPECT_FALSE(outcomes[1].error.empty());
}

const std::vector<std::uint8_t> *entry(const views::EncodedFiles &files, const std::string &name) {
  for (const auto &[path, bytes] : files)
    if (path == name)
      return &bytes;
  return nullptr;
}

// A frame as polard's pipeline makes it with [publish] planes listing validity and
// aolp_sigma: bilinear planes of a mosaic with a saturated and a dark block, and
// compute_confidence's planes at 6 dB.
TestFrame confidence_frame(int width, int height, std::uint64_t frame_id) {
  TestFrame f = make_frame(width, height, frame_id);
  auto mosaic = std::make_shared<ImageF>(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float v = 0.4f + 0.2f * std::sin(0.2f * float(x)) * std::cos(0.15f * float(y)) + 0.1f * float((x & 1) + (y & 1));
      mosaic->at(x, y) = x < 8 && y < 8 ? 1.0f : x >= width - 8 && y < 8 ? 0.001f : v;
    }
  auto planes = std::make_shared<PolarPlanes>();
  DemosaicSettings s;
  s.method = "bilinear";
  auto d = make_demosaicer(s, kernels::select_kernel_set());
  EXPECT_TRUE(d.ok()) << d.message();
  EXPECT_TRUE((*d)->run(*mosaic, {}, *planes).ok());
  EXPECT_TRUE(compute_confidence({mosaic.get(), 6.0, 12}, {}, confidence_calibration("bilinear"), *planes).ok());
  f.source.planes = planes;
  f.source.raw = mosaic;
  return f;
}

TEST(ViewTapTest, SnapshotZipHoldsTheConfidencePlanesWhenTheConfigComputesThem) {
  DaemonConfig computes;
  computes.publish.planes = {"intensity", "aolp", "dolp", "validity", "aolp_sigma"};
  const auto f = confidence_frame(64, 48, 12);
  for (const bool with_confidence : {true, false}) {
    HttpCounters counters;
    Pictures pictures;
    std::mutex m;
    std::condition_variable cv;
    std::optional<SnapshotOutcome> outcome;
    ViewTap tap(config(), counters, pictures.sink(),
                publish::snapshot_plane_kinds(with_confidence ? computes : DaemonConfig{}));
    ASSERT_TRUE(tap.request_snapshot(Clock::now() + 5s, [&](SnapshotOutcome o) {
      std::lock_guard lock(m);
      outcome = std::move(o);
      cv.notify_all();
    }));
    tap.frame_published(f.header, f.source);
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, 20s, [&] { return outcome.has_value(); }));
    ASSERT_EQ(outcome->kind, SnapshotOutcome::Kind::Made) << outcome->error;
    const auto files = test::unzipped_files(outcome->zip);
    const auto *validity = entry(files, "polard-TAP1-12/validity.png");
    const auto *sigma = entry(files, "polard-TAP1-12/aolp_sigma.tiff");
    ASSERT_NE(entry(files, "polard-TAP1-12/intensity.tiff"), nullptr);
    if (!with_confidence) {
      // Not in the config's planes: left out, as polarctl snapshot's default leaves them out.
      EXPECT_EQ(validity, nullptr);
      EXPECT_EQ(sigma, nullptr);
      continue;
    }
    ASSERT_NE(validity, nullptr);
    ASSERT_NE(sigma, nullptr);
    const cv::Mat bits = cv::imdecode(*validity, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(bits.type(), CV_8UC1);
    ASSERT_EQ(std::size_t(bits.total()), f.source.planes->validity.size());
    EXPECT_TRUE(std::equal(bits.datastart, bits.dataend, f.source.planes->validity.data()));
    std::uint8_t seen = 0;
    for (std::size_t k = 0; k < f.source.planes->validity.size(); ++k)
      seen |= f.source.planes->validity.data()[k];
    EXPECT_TRUE((seen & kValiditySaturated) && (seen & kValidityDark)) << int(seen);
    const cv::Mat radians = cv::imdecode(*sigma, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(radians.type(), CV_32FC1);
    ASSERT_EQ(std::size_t(radians.total()), f.source.planes->aolp_sigma.size());
    EXPECT_TRUE(std::equal(radians.ptr<float>(), radians.ptr<float>() + radians.total(),
                           f.source.planes->aolp_sigma.data()));
    // The metadata describes them as polarctl snapshot's header does.
    const auto *metadata = entry(files, "polard-TAP1-12/metadata.json");
    ASSERT_NE(metadata, nullptr);
    const std::string json(metadata->begin(), metadata->end());
    EXPECT_NE(json.find("PLANE_KIND_VALIDITY"), std::string::npos) << json;
    EXPECT_NE(json.find("PLANE_KIND_AOLP_SIGMA"), std::string::npos) << json;
  }
}

} // namespace
} // namespace polar::web
