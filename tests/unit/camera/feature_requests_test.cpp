// The feature request queue (camera/feature_requests.h) without a camera: names checked
// against the allow-list at once, the queue bounded and closed outside open()..close(),
// requests served without a camera answered Busy with the supervisor's reason, every
// `done` called exactly once, and the blocking forms' timeout.
#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "camera/feature_requests.h"

namespace polar::camera {
namespace {

using namespace std::chrono_literals;

class FeatureRequestsTest : public ::testing::Test {
protected:
  FeatureRequestsTest()
      : requests("CAM1", 2,
                 FeatureRequestHooks{
                     .set = [this](const FeatureSpec &, const FeatureValue &, const FeatureDone &) { ++sets; },
                     .not_connected_message = [] { return std::string("camera 'CAM1' is not connected (state Lost)"); },
                     .wake = [this] { ++wakes; },
                 }) {}

  // A set request whose answer lands in `answers`.
  void set(const std::string &name, FeatureValue value = 1.0) {
    requests.set_feature(name, std::move(value), [this](FeatureResult<FeatureValue> r) { answers.push_back(r); });
  }

  std::atomic<int> sets{0}, wakes{0};
  std::vector<FeatureResult<FeatureValue>> answers;
  FeatureRequests requests;
};

void expect_error(const FeatureResult<FeatureValue> &r, FeatureErrorCode code, const std::string &feature,
                  const std::string &text) {
  ASSERT_TRUE(is_error(r));
  EXPECT_EQ(error_of(r).code, code);
  EXPECT_EQ(error_of(r).feature, feature);
  EXPECT_NE(error_of(r).message.find(text), std::string::npos) << error_of(r).message;
}

TEST_F(FeatureRequestsTest, UnknownNamesAreRefusedAtOnceNamingTheAllowList) {
  requests.open();
  set("DeviceReset");
  ASSERT_EQ(answers.size(), 1u);
  expect_error(answers[0], FeatureErrorCode::UnknownFeature, "DeviceReset", "accepted: ExposureTime, Gain");
  EXPECT_FALSE(requests.pending());
  EXPECT_EQ(wakes.load(), 0);

  FeatureResult<NamedFeatureValues> got;
  requests.get_features({"Width", "Bogus", "Gain"}, [&](FeatureResult<NamedFeatureValues> r) { got = r; });
  ASSERT_TRUE(is_error(got));
  EXPECT_EQ(error_of(got).code, FeatureErrorCode::UnknownFeature);
  EXPECT_EQ(error_of(got).feature, "Bogus") << "all-or-nothing: the first unknown name fails the request";
  EXPECT_FALSE(requests.pending());
}

TEST_F(FeatureRequestsTest, RefusedBeforeOpenAndAfterClose) {
  set("Gain");
  ASSERT_EQ(answers.size(), 1u);
  expect_error(answers[0], FeatureErrorCode::Unavailable, "Gain", "camera 'CAM1': stopped, taking no requests");
  requests.open();
  set("Gain");
  EXPECT_EQ(answers.size(), 1u) << "queued, not answered yet";
  requests.close();
  set("Gain");
  ASSERT_EQ(answers.size(), 2u);
  expect_error(answers[1], FeatureErrorCode::Unavailable, "Gain", "stopped, taking no requests");
  EXPECT_TRUE(requests.pending()) << "what was queued before close() is still served";
  EXPECT_TRUE(requests.serve(nullptr));
  EXPECT_EQ(answers.size(), 3u);
}

TEST_F(FeatureRequestsTest, DeviceTemperatureIsReadOnly) {
  requests.open();
  set("DeviceTemperature", 30.0);
  ASSERT_EQ(answers.size(), 1u) << "refused at once";
  expect_error(answers[0], FeatureErrorCode::ReadOnly, "DeviceTemperature",
               "DeviceTemperature is read-only; writable: ExposureTime, Gain,");
  EXPECT_EQ(answers[0].index(), 1u);
  EXPECT_FALSE(requests.pending());
  int got = 0;
  requests.get_features({"DeviceTemperature"}, [&](FeatureResult<NamedFeatureValues>) { ++got; });
  EXPECT_TRUE(requests.pending()) << "a read is queued for the camera";
  requests.serve(nullptr);
  EXPECT_EQ(got, 1);
}

TEST_F(FeatureRequestsTest, TheQueueIsBoundedAndEachQueuedRequestWakesTheSupervisor) {
  requests.open();
  set("Gain");
  set("ExposureTime");
  EXPECT_EQ(wakes.load(), 2);
  set("Width", std::int64_t(64));
  ASSERT_EQ(answers.size(), 1u) << "the third of at most 2 pending is refused at once";
  expect_error(answers[0], FeatureErrorCode::Busy, "Width", "camera 'CAM1': too many pending requests (2); try again");
  EXPECT_EQ(wakes.load(), 2);
}

// control.proto: UNAVAILABLE is "camera not open (state IDLE, LOST or REOPENING)"; BUSY is
// for what cannot be done in the current state of an open camera (issue 22: this said BUSY).
TEST_F(FeatureRequestsTest, ServedWithoutACameraTheyAreUnavailableWithTheSupervisorsReason) {
  requests.open();
  set("Gain");
  FeatureResult<NamedFeatureValues> got;
  int get_answers = 0;
  requests.get_features({"Width"}, [&](FeatureResult<NamedFeatureValues> r) {
    got = r;
    ++get_answers;
  });
  EXPECT_TRUE(requests.pending());
  EXPECT_TRUE(requests.serve(nullptr));
  EXPECT_FALSE(requests.pending());
  EXPECT_FALSE(requests.serve(nullptr)) << "nothing left to run";
  ASSERT_EQ(answers.size(), 1u);
  expect_error(answers[0], FeatureErrorCode::Unavailable, "Gain", "camera 'CAM1' is not connected (state Lost)");
  EXPECT_EQ(get_answers, 1);
  ASSERT_TRUE(is_error(got));
  EXPECT_EQ(error_of(got).code, FeatureErrorCode::Unavailable);
  EXPECT_EQ(error_of(got).feature, "") << "a get names no single feature";
  EXPECT_EQ(sets.load(), 0) << "no camera: the write hook is never called";
}

TEST_F(FeatureRequestsTest, BlockingFormsAnswerBusyWhenNobodyServesInTime) {
  requests.open();
  const auto start = std::chrono::steady_clock::now();
  auto r = requests.get_feature("ExposureTime", 50ms);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 50ms);
  expect_error(r, FeatureErrorCode::Busy, "ExposureTime", "camera 'CAM1': no answer within the timeout");
  expect_error(requests.set_feature("Gain", FeatureValue(2.0), 10ms), FeatureErrorCode::Busy, "Gain",
               "no answer within the timeout");
  // Their requests stay queued; serving them later answers nobody's future harmfully.
  EXPECT_TRUE(requests.serve(nullptr));
  // Refused at once: no waiting for the timeout.
  const auto unknown_start = std::chrono::steady_clock::now();
  expect_error(requests.get_feature("Bogus", 10s), FeatureErrorCode::UnknownFeature, "Bogus", "unknown feature");
  EXPECT_LT(std::chrono::steady_clock::now() - unknown_start, 1s);
}

} // namespace
} // namespace polar::camera
