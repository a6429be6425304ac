// The per-pixel confidence (docs/confidence.md) through the real processes: polard on a noisy
// fake camera publishing the validity and aolp_sigma planes when [publish] planes lists them,
// its snapshots carrying them (and polarctl snapshot writing them), and a snapshot that asks
// for one the config does not compute refused with what to change.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <gtest/gtest.h>
#include <numbers>
#include <string>
#include <zmq.hpp>

#include <opencv2/imgcodecs.hpp>

#include "child_process.h"
#include "control_request.h"
#include "core/mosaic_io.h"
#include "live_daemon.h"
#include "live_daemon_test.h"
#include "polar/v1/control.pb.h"
#include "polar/v1/frame.pb.h"
#include "received_frame.h"

namespace polar {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

class DaemonConfidenceTest : public test::LiveDaemonTest {
protected:
  DaemonConfidenceTest() : LiveDaemonTest("polard-confidence") {}

  // polard on a noisy 320x256 fake camera publishing `planes`; its endpoints.
  test::DaemonEndpoints start(const std::string &serial, const std::string &planes) {
    start_camera(serial, {"--width", "320", "--height", "256", "--fps", "10", "--noise"});
    test::DaemonEndpoints ep;
    std::string error;
    daemon_ = test::start_polard(write_config(serial, "", planes), ep, error);
    EXPECT_TRUE(daemon_) << error;
    if (daemon_) {
      EXPECT_TRUE(daemon_->wait_for_output("streaming", 30s)) << daemon_->output();
    }
    return ep;
  }

  zmq::context_t context_{1};
};

TEST_F(DaemonConfidenceTest, PublishedFramesAndSnapshotsCarryTheValidityAndSigmaPlanes) {
  const std::string serial = test::unique_serial("CF", "P");
  const auto ep = start(serial, "intensity,aolp,validity,aolp_sigma");
  ASSERT_TRUE(daemon_);

  zmq::socket_t sub(context_, zmq::socket_type::sub);
  sub.set(zmq::sockopt::rcvtimeo, 15000);
  sub.set(zmq::sockopt::subscribe, serial + "/polar");
  sub.connect(ep.publish);
  auto frame = test::receive_frame(sub);
  ASSERT_TRUE(frame) << "no frame published\n" << daemon_->output();
  const auto &h = frame->header;
  ASSERT_EQ(h.planes_size(), 4);
  ASSERT_EQ(frame->parts.size(), 2u + 4u);
  const auto &validity = h.planes(2), &sigma = h.planes(3);
  EXPECT_EQ(validity.kind(), v1::PLANE_KIND_VALIDITY);
  EXPECT_EQ(validity.dtype(), v1::PLANE_DTYPE_U8);
  EXPECT_EQ(validity.scale(), 1.0);
  EXPECT_EQ(validity.byte_size(), 320u * 256u);
  EXPECT_EQ(sigma.kind(), v1::PLANE_KIND_AOLP_SIGMA);
  EXPECT_EQ(sigma.dtype(), v1::PLANE_DTYPE_F32);

  const auto *bits = static_cast<const std::uint8_t *>(frame->parts[4].data());
  const auto *sigmas = static_cast<const float *>(frame->parts[5].data());
  std::size_t valid = 0;
  for (std::size_t i = 0; i < 320u * 256u; ++i) {
    ASSERT_LE(bits[i], 7) << "pixel " << i << ": only the three bits";
    ASSERT_TRUE(sigmas[i] > 0.0f && sigmas[i] <= float(std::numbers::pi / std::sqrt(12.0)) + 1e-6f)
        << "pixel " << i << ": " << sigmas[i];
    valid += bits[i] == 0;
    if (bits[i] == 0) {
      ASSERT_LT(sigmas[i], 0.5f) << "pixel " << i << ": a valid pixel's angle is known to better than 29 degrees";
    }
  }
  // The spheres scene: lit, mostly polarised, some dark background.
  EXPECT_GT(valid, 320u * 256u / 4) << "valid pixels";
  EXPECT_LT(valid, 320u * 256u) << "the scene has dark and unpolarised parts";

  // polarctl snapshot asks for the default planes, which include the ones polard computes.
  const fs::path out = dir_ / "snap";
  auto r = test::run_command({test::binary("client/polarctl"), "snapshot", "--endpoint", ep.control, "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const cv::Mat snap_validity = cv::imread((out / "validity.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(snap_validity.empty()) << r.out;
  EXPECT_EQ(snap_validity.depth(), CV_8U);
  EXPECT_EQ(snap_validity.cols, 320);
  auto snap_sigma = read_float_tiff((out / "aolp_sigma.tiff").string());
  ASSERT_TRUE(snap_sigma.ok()) << snap_sigma.message();
  EXPECT_EQ(snap_sigma->width(), 320);
}

TEST_F(DaemonConfidenceTest, ASnapshotOfAConfidencePlaneTheConfigDoesNotComputeNamesTheKey) {
  const std::string serial = test::unique_serial("CF", "N");
  const auto ep = start(serial, "intensity,aolp,dolp");
  ASSERT_TRUE(daemon_);
  v1::Request request;
  request.set_request_id(7);
  request.mutable_snapshot()->add_planes(v1::PLANE_KIND_VALIDITY);
  const v1::Reply reply = test::ask_control(context_, ep.control, request);
  ASSERT_TRUE(reply.has_error()) << reply.DebugString();
  EXPECT_EQ(reply.error().code(), v1::ERROR_CODE_FAILED_PRECONDITION);
  EXPECT_NE(reply.error().message().find("it is computed only when [publish] planes lists validity"),
            std::string::npos)
      << reply.error().message();
  // The daemon goes on serving.
  EXPECT_EQ(test::ask_status(context_, ep.control).state(), v1::CAMERA_STATE_STREAMING);
}

} // namespace
} // namespace polar
