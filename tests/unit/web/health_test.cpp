#include "web/health.h"

#include <gtest/gtest.h>

#include "metrics_status_example.h"

namespace polar::web {
namespace {

using test::full_status;

constexpr std::uint64_t kSince = 1'797'000'000'000'000'000ull; // 2026-12-11T14:40:00Z

v1::StatusReply in_state(v1::CameraState state, const std::string &last_error = "") {
  auto s = full_status();
  s.clear_trigger(); // free-running; the trigger test below sets its own
  s.set_state(state);
  s.set_state_since_ns(kSince);
  s.set_last_error(last_error);
  return s;
}

TEST(Health, StreamingIsHealthy) {
  const auto h = health_of(in_state(v1::CAMERA_STATE_STREAMING));
  EXPECT_TRUE(h.ok);
  EXPECT_EQ(h.reason, "streaming since 2026-12-11T14:40:00Z, 24.5 fps in, 23.8 fps out");
}

TEST(Health, ATriggeredCameraWaitingForItsTriggerIsHealthyAndSaysSo) {
  auto s = in_state(v1::CAMERA_STATE_STREAMING);
  s.mutable_trigger()->set_mode("software");
  s.mutable_trigger()->set_waiting(true);
  s.mutable_trigger()->set_seconds_since_frame(42.04);
  auto h = health_of(s);
  EXPECT_TRUE(h.ok);
  EXPECT_EQ(h.reason, "streaming since 2026-12-11T14:40:00Z, 24.5 fps in, 23.8 fps out, waiting for software "
                      "triggers (last frame 42.0 s ago)");
  s.mutable_trigger()->set_seconds_since_frame(-1);
  h = health_of(s);
  EXPECT_TRUE(h.ok);
  EXPECT_NE(h.reason.find("waiting for software triggers (no frame yet)"), std::string::npos) << h.reason;
}

TEST(Health, StreamingIsHealthyEvenAfterAnEarlierLoss) {
  // last_error stays from the last loss; streaming again is healthy all the same.
  EXPECT_TRUE(health_of(in_state(v1::CAMERA_STATE_STREAMING, "no good frame for 1 s")).ok);
}

TEST(Health, LostSaysSinceWhenAndWhy) {
  const auto h = health_of(in_state(v1::CAMERA_STATE_LOST, "control channel lost\n(GVCP timeout)"));
  EXPECT_FALSE(h.ok);
  EXPECT_EQ(h.reason, "camera SER123 lost since 2026-12-11T14:40:00Z: control channel lost (GVCP timeout)");
  EXPECT_EQ(h.reason.find('\n'), std::string::npos) << "one line";
}

TEST(Health, NeverFoundIsNotCalledLost) {
  auto s = in_state(v1::CAMERA_STATE_LOST, "camera SER123 not found");
  s.set_frames_received(0);
  s.set_reconnects(0);
  const auto h = health_of(s);
  EXPECT_FALSE(h.ok);
  EXPECT_EQ(h.reason, "camera SER123 not opened yet, trying since 2026-12-11T14:40:00Z: camera SER123 not found");
}

TEST(Health, EveryOtherStateIsUnhealthyWithItsReason) {
  const auto idle = health_of(in_state(v1::CAMERA_STATE_IDLE));
  EXPECT_FALSE(idle.ok);
  EXPECT_EQ(idle.reason, "no camera opened yet (camera SER123)");
  const auto opened = health_of(in_state(v1::CAMERA_STATE_OPENED));
  EXPECT_FALSE(opened.ok);
  EXPECT_EQ(opened.reason, "camera SER123 opened but not streaming since 2026-12-11T14:40:00Z");
  const auto reopening = health_of(in_state(v1::CAMERA_STATE_REOPENING, "no good frame for 1 s"));
  EXPECT_FALSE(reopening.ok);
  EXPECT_EQ(reopening.reason, "camera SER123 being reopened since 2026-12-11T14:40:00Z: no good frame for 1 s");
  const auto unknown = health_of(in_state(v1::CAMERA_STATE_UNSPECIFIED));
  EXPECT_FALSE(unknown.ok);
  EXPECT_EQ(unknown.reason, "camera SER123 in an unknown state (0)");
}

TEST(Health, LostWithoutAnErrorHasNoDanglingColon) {
  const auto h = health_of(in_state(v1::CAMERA_STATE_LOST));
  EXPECT_EQ(h.reason, "camera SER123 lost since 2026-12-11T14:40:00Z");
}

} // namespace
} // namespace polar::web
