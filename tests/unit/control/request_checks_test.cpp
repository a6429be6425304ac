// The control request shape checks on their own (no sockets): each malformed request is
// answered with the error code and field a client is promised, well-formed ones pass,
// and every limit is tested at its edge.
#include <chrono>
#include <limits>
#include <string>
#include <span>
#include <variant>

#include <gtest/gtest.h>

#include "control/request_checks.h"

namespace {

using namespace polar;
using namespace polar::control;
using namespace std::chrono_literals;

void expect_error(const std::optional<ControlError> &e, v1::ErrorCode code, const std::string &field) {
  ASSERT_TRUE(e.has_value()) << "expected an error for " << field;
  EXPECT_EQ(e->code, code) << e->message;
  EXPECT_EQ(e->field, field) << e->message;
  EXPECT_NE(e->message.find("accepted"), std::string::npos)
      << "the message says what is accepted: " << e->message;
}

TEST(RequestChecks, FeatureNamesAreGenICamIdentifiers) {
  for (const char *good : {"ExposureTime", "_private", "A", "Gain2", "a_b_C_9"})
    EXPECT_TRUE(is_feature_name(good)) << good;
  for (const char *bad : {"", "2Gain", "Exposure Time", "Gain-1", "Gain.Raw", "Gäin", "Gain\n"})
    EXPECT_FALSE(is_feature_name(bad)) << bad;
  EXPECT_TRUE(is_feature_name(std::string(kMaxFeatureNameBytes, 'x')));
  EXPECT_FALSE(is_feature_name(std::string(kMaxFeatureNameBytes + 1, 'x')));
}

TEST(RequestChecks, FeatureNameErrorsNameTheField) {
  EXPECT_FALSE(check_feature_name("ExposureTime", "f"));
  expect_error(check_feature_name("", "f"), v1::ERROR_CODE_BAD_REQUEST, "f");
  expect_error(check_feature_name("9lives", "f"), v1::ERROR_CODE_BAD_REQUEST, "f");
  const auto too_long = check_feature_name(std::string(kMaxFeatureNameBytes + 1, 'x'), "f");
  expect_error(too_long, v1::ERROR_CODE_BAD_REQUEST, "f");
  EXPECT_NE(too_long->message.find("257 bytes"), std::string::npos) << too_long->message;
}

TEST(RequestChecks, GetFeatureTakesOneTo64ValidNames) {
  v1::GetFeatureRequest r;
  expect_error(check_get_feature(r), v1::ERROR_CODE_BAD_REQUEST, "get_feature.names");
  r.add_names("ExposureTime");
  EXPECT_FALSE(check_get_feature(r));
  while (std::size_t(r.names_size()) < kMaxFeatureNames)
    r.add_names("Gain");
  EXPECT_FALSE(check_get_feature(r)) << "64 names are accepted";
  r.add_names("Gain");
  expect_error(check_get_feature(r), v1::ERROR_CODE_BAD_REQUEST, "get_feature.names");

  v1::GetFeatureRequest bad_second;
  bad_second.add_names("Gain");
  bad_second.add_names("not a name");
  expect_error(check_get_feature(bad_second), v1::ERROR_CODE_BAD_REQUEST, "get_feature.names[1]");
}

TEST(RequestChecks, SetFeatureNeedsANameAndASaneValue) {
  v1::SetFeatureRequest r;
  r.mutable_value()->set_int_value(5);
  expect_error(check_set_feature(r), v1::ERROR_CODE_BAD_REQUEST, "set_feature.name");

  r.set_name("Gain");
  EXPECT_FALSE(check_set_feature(r));
  r.mutable_value()->set_bool_value(true);
  EXPECT_FALSE(check_set_feature(r));
  r.mutable_value()->set_float_value(-1.5);
  EXPECT_FALSE(check_set_feature(r));

  r.mutable_value()->clear_value();
  expect_error(check_set_feature(r), v1::ERROR_CODE_BAD_REQUEST, "set_feature.value");

  for (double v : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()}) {
    r.mutable_value()->set_float_value(v);
    expect_error(check_set_feature(r), v1::ERROR_CODE_INVALID_VALUE, "set_feature.value.float_value");
  }

  r.mutable_value()->set_string_value(std::string(kMaxStringValueBytes, 'a'));
  EXPECT_FALSE(check_set_feature(r)) << "4096 bytes are accepted";
  r.mutable_value()->set_string_value(std::string(kMaxStringValueBytes + 1, 'a'));
  expect_error(check_set_feature(r), v1::ERROR_CODE_BAD_REQUEST, "set_feature.value.string_value");
}

TEST(RequestChecks, SnapshotTimeoutUpToTheLimit) {
  const SnapshotLimits limits{2000ms, 30000ms};
  v1::SnapshotRequest r;
  EXPECT_FALSE(check_snapshot(r, limits)) << "0 means the default";
  r.set_timeout_ms(30000);
  EXPECT_FALSE(check_snapshot(r, limits));
  r.set_timeout_ms(30001);
  const auto e = check_snapshot(r, limits);
  expect_error(e, v1::ERROR_CODE_BAD_REQUEST, "snapshot.timeout_ms");
  EXPECT_NE(e->message.find("default 2000"), std::string::npos) << e->message;
  EXPECT_NE(e->message.find("to 30000"), std::string::npos) << e->message;
}

TEST(RequestChecks, SnapshotPlanesAreKnownKindsListedOnce) {
  const SnapshotLimits limits;
  v1::SnapshotRequest r;
  for (auto k : {v1::PLANE_KIND_RAW, v1::PLANE_KIND_INTENSITY, v1::PLANE_KIND_AOLP, v1::PLANE_KIND_DOLP,
                 v1::PLANE_KIND_S1, v1::PLANE_KIND_S2})
    r.add_planes(k);
  EXPECT_FALSE(check_snapshot(r, limits)) << "every kind the daemon produces, once each";

  v1::SnapshotRequest twice;
  twice.add_planes(v1::PLANE_KIND_AOLP);
  twice.add_planes(v1::PLANE_KIND_DOLP);
  twice.add_planes(v1::PLANE_KIND_AOLP);
  const auto e = check_snapshot(twice, limits);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->code, v1::ERROR_CODE_BAD_REQUEST);
  EXPECT_EQ(e->field, "snapshot.planes[2]");
  EXPECT_NE(e->message.find("listed twice"), std::string::npos) << e->message;

  for (int kind : {int(v1::PLANE_KIND_UNSPECIFIED), 999}) {
    v1::SnapshotRequest unknown;
    unknown.add_planes(v1::PLANE_KIND_RAW);
    unknown.add_planes(v1::PlaneKind(kind));
    expect_error(check_snapshot(unknown, limits), v1::ERROR_CODE_BAD_REQUEST, "snapshot.planes[1]");
  }
}

// A trigger's planes and timeout follow the snapshot's rules under its own field names; a
// header-only trigger lists no planes.
TEST(RequestChecks, TriggerPlanesTimeoutAndHeaderOnly) {
  const SnapshotLimits limits{2000ms, 30000ms};
  v1::TriggerRequest r;
  EXPECT_FALSE(check_trigger(r, limits));
  r.set_header_only(true);
  r.set_at_host_ns(std::numeric_limits<std::uint64_t>::max()); // when is the handler's to judge
  EXPECT_FALSE(check_trigger(r, limits));
  r.add_planes(v1::PLANE_KIND_RAW);
  expect_error(check_trigger(r, limits), v1::ERROR_CODE_BAD_REQUEST, "trigger.planes");
  r.set_header_only(false);
  EXPECT_FALSE(check_trigger(r, limits));
  r.add_planes(v1::PLANE_KIND_RAW);
  const auto twice = check_trigger(r, limits);
  ASSERT_TRUE(twice);
  EXPECT_EQ(twice->code, v1::ERROR_CODE_BAD_REQUEST);
  EXPECT_EQ(twice->field, "trigger.planes[1]");
  v1::TriggerRequest slow;
  slow.set_timeout_ms(30001);
  expect_error(check_trigger(slow, limits), v1::ERROR_CODE_BAD_REQUEST, "trigger.timeout_ms");
}

// Recording names are file names in [record] directory, never paths: nothing that could
// climb out of it, name another directory or hide a file passes.
TEST(RequestChecks, RecordingNamesAreFileNamesOnly) {
  for (const char *good : {"run1.h5", "a.hdf5", "2026-12-18_lab.A.h5", "x-y_z.h5"})
    EXPECT_TRUE(is_recording_name(good)) << good;
  const std::string nul_name("a\0b.h5", 6);
  for (const std::string &bad :
       {std::string(""), std::string(".h5"), std::string("..h5"), std::string("../x.h5"), std::string("/tmp/x.h5"),
        std::string("dir/x.h5"), std::string(".hidden.h5"), std::string("x.h5/"), std::string("x.txt"),
        std::string("x.h5.tmp"), std::string("x h5.h5"), std::string("x\\y.h5"), std::string("\xc3\xa9.h5"), nul_name,
        std::string("..") , std::string(256 - 3, 'a') + ".h5"})
    EXPECT_FALSE(is_recording_name(bad)) << bad;
  EXPECT_TRUE(is_recording_name(std::string(255 - 3, 'a') + ".h5")) << "255 bytes is the limit";

  v1::StartRecordingRequest r;
  r.set_name("../../etc/passwd.h5");
  expect_error(check_start_recording(r), v1::ERROR_CODE_BAD_REQUEST, "start_recording.name");
  r.set_name("");
  expect_error(check_start_recording(r), v1::ERROR_CODE_BAD_REQUEST, "start_recording.name");
  r.set_name("ok.h5");
  EXPECT_FALSE(check_start_recording(r));
}

TEST(RequestChecks, RecordingLimitsAreSane) {
  v1::StartRecordingRequest r;
  r.set_name("ok.h5");
  r.set_max_frames(std::numeric_limits<std::uint64_t>::max());
  r.set_max_seconds(60);
  EXPECT_FALSE(check_start_recording(r));
  for (double bad : {-1.0, 1e8, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    r.set_max_seconds(bad);
    const auto e = check_start_recording(r);
    ASSERT_TRUE(e) << bad;
    EXPECT_EQ(e->field, "start_recording.max_seconds");
  }
  r.set_max_seconds(0);
  r.set_compression(std::string(65, 'x'));
  expect_error(check_start_recording(r), v1::ERROR_CODE_BAD_REQUEST, "start_recording.compression");
}

TEST(RequestChecks, ParseRequestRunsTheRecordingChecks) {
  v1::Request request;
  request.set_request_id(7);
  request.mutable_start_recording()->set_name("a/b.h5");
  std::string bytes = request.SerializeAsString();
  auto parsed = parse_request(std::span(reinterpret_cast<const std::uint8_t *>(bytes.data()), bytes.size()), 65536, {});
  ASSERT_TRUE(std::holds_alternative<RequestRefusal>(parsed));
  EXPECT_EQ(std::get<RequestRefusal>(parsed).request_id, 7u);
  EXPECT_EQ(std::get<RequestRefusal>(parsed).error.field, "start_recording.name");
  request.mutable_stop_recording();
  bytes = request.SerializeAsString();
  parsed = parse_request(std::span(reinterpret_cast<const std::uint8_t *>(bytes.data()), bytes.size()), 65536, {});
  EXPECT_TRUE(std::holds_alternative<v1::Request>(parsed));
}

} // namespace
