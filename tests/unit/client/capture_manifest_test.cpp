// DIR/manifest.json of a synchronised capture (client/capture_manifest.h): the cameras'
// times, their spread, the missed cameras, as JSON a script reads.
#include <string>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "capture_manifest.h"

namespace polarctl {
namespace {

polar::v1::FrameHeader header(const std::string &serial, std::uint64_t frame, std::uint64_t device_ts,
                              std::uint64_t arrival, std::uint64_t mapped = 0) {
  polar::v1::FrameHeader h;
  h.set_camera_serial(serial);
  h.set_frame_id(frame);
  h.set_timestamp_ns(device_ts);
  h.set_host_timestamp_ns(arrival);
  if (mapped) {
    h.mutable_device_time()->set_host_ns(mapped);
    h.mutable_device_time()->set_uncertainty_ns(40'000);
    h.mutable_device_time()->set_source(polar::v1::DeviceTime::SOURCE_ARRIVAL_FIT);
  }
  auto *t = h.mutable_trigger();
  t->set_trigger_id(99);
  t->set_scheduled_ns(1000);
  t->set_issued_ns(arrival - 5'000'000);
  t->set_acknowledged_ns(arrival - 4'000'000);
  return h;
}

TEST(MaxPairwiseDifference, IsTheRange) {
  const std::vector<std::uint64_t> three = {30, 10, 25};
  EXPECT_EQ(max_pairwise_difference(three), 20u);
  const std::vector<std::uint64_t> one = {7};
  EXPECT_EQ(max_pairwise_difference(one), 0u);
  EXPECT_EQ(max_pairwise_difference({}), std::nullopt);
  const std::vector<std::uint64_t> wide = {0, 18446744073709551615ULL};
  EXPECT_EQ(max_pairwise_difference(wide), 18446744073709551615ULL) << "no signed overflow";
}

TEST(CapturedCamera, FromTheReplyHeader) {
  const auto c = captured_camera(header("S1", 12, 500, 2'000'000'000, 1'999'000'000), "tcp://h:1", "S1");
  EXPECT_EQ(c.serial, "S1");
  EXPECT_EQ(c.frame_id, 12u);
  EXPECT_EQ(c.timestamp_ns, 500u);
  EXPECT_EQ(c.host_timestamp_ns, 2'000'000'000u);
  ASSERT_TRUE(c.device_time);
  EXPECT_EQ(c.device_time->host_ns, 1'999'000'000u);
  EXPECT_EQ(c.device_time->uncertainty_ns, 40'000u);
  EXPECT_EQ(c.device_time->source, "ARRIVAL_FIT");
  EXPECT_EQ(c.trigger_id, 99u);
  EXPECT_EQ(c.issued_ns, 1'995'000'000u);
  EXPECT_FALSE(captured_camera(header("S1", 12, 500, 2'000'000'000), "", "").device_time);
}

TEST(TimestampSpread, MappedTimesWhenEveryCameraHasOne) {
  std::vector<CapturedCamera> cams = {captured_camera(header("A", 1, 100, 5'000'000'000, 4'000'000'000), "", ""),
                                      captured_camera(header("B", 1, 900, 5'000'300'000, 4'000'002'000), "", ""),
                                      captured_camera(header("C", 1, 50, 5'000'100'000, 3'999'999'000), "", "")};
  auto s = timestamp_spread(cams);
  EXPECT_EQ(s.basis, "device_time");
  EXPECT_EQ(s.max_difference_ns, 3000u);
  // One camera unmapped: the device timestamps of all.
  cams[1].device_time.reset();
  s = timestamp_spread(cams);
  EXPECT_EQ(s.basis, "timestamp_ns");
  EXPECT_EQ(s.max_difference_ns, 850u);
  EXPECT_EQ(timestamp_spread({}).max_difference_ns, std::nullopt);
}

TEST(ManifestJson, ParsesAndHoldsEveryField) {
  CaptureManifest m;
  m.trigger_id = 18446744073709551615ULL;
  m.at_host_ns = 1734500000123456789ULL;
  m.cameras = {captured_camera(header("A\"1", 7, 100, 5'000'000'000, 4'000'000'000), "tcp://127.0.0.1:1", "A_1"),
               captured_camera(header("B", 9, 200, 5'002'000'000), "tcp://127.0.0.1:2", "B")};
  m.missed = {{"C", "tcp://127.0.0.1:3", "polard refused: TIMEOUT: no frame\nwithin 2000 ms"}};
  const std::string text = manifest_json(m);
  google::protobuf::Struct parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text, &parsed).ok()) << text;
  const auto &f = parsed.fields();
  // Exact 64-bit numbers in the text (a double would round them).
  EXPECT_NE(text.find("\"trigger_id\": 18446744073709551615,"), std::string::npos) << text;
  EXPECT_NE(text.find("\"at_host_ns\": 1734500000123456789,"), std::string::npos) << text;
  EXPECT_EQ(f.at("at_utc").string_value(), "2024-12-18T05:33:20.123456789Z");
  const auto &cams = f.at("cameras").list_value().values();
  ASSERT_EQ(cams.size(), 2);
  const auto &a = cams[0].struct_value().fields();
  EXPECT_EQ(a.at("serial").string_value(), "A\"1");
  EXPECT_EQ(a.at("endpoint").string_value(), "tcp://127.0.0.1:1");
  EXPECT_EQ(a.at("directory").string_value(), "A_1");
  EXPECT_EQ(a.at("frame_id").number_value(), 7);
  EXPECT_EQ(a.at("device_time").struct_value().fields().at("source").string_value(), "ARRIVAL_FIT");
  EXPECT_EQ(a.at("device_time").struct_value().fields().at("uncertainty_ns").number_value(), 40000);
  EXPECT_EQ(a.at("trigger").struct_value().fields().at("trigger_id").number_value(), 99);
  EXPECT_EQ(a.at("trigger").struct_value().fields().at("issued_ns").number_value(), 4'995'000'000.0);
  const auto &b = cams[1].struct_value().fields();
  EXPECT_EQ(b.at("device_time").kind_case(), google::protobuf::Value::kNullValue);
  EXPECT_EQ(f.at("timestamp_spread").struct_value().fields().at("basis").string_value(), "timestamp_ns");
  EXPECT_EQ(f.at("timestamp_spread").struct_value().fields().at("max_difference_ns").number_value(), 100);
  EXPECT_EQ(f.at("arrival_spread_ns").number_value(), 2'000'000);
  EXPECT_EQ(f.at("issued_spread_ns").number_value(), 2'000'000);
  const auto &missed = f.at("missed").list_value().values();
  ASSERT_EQ(missed.size(), 1);
  EXPECT_EQ(missed[0].struct_value().fields().at("camera").string_value(), "C");
  EXPECT_EQ(missed[0].struct_value().fields().at("error").string_value(),
            "polard refused: TIMEOUT: no frame\nwithin 2000 ms");
}

TEST(ManifestJson, NoCamerasAtAll) {
  CaptureManifest m;
  m.trigger_id = 1;
  m.missed = {{"tcp://127.0.0.1:9", "tcp://127.0.0.1:9", "nothing listens"}};
  const std::string text = manifest_json(m);
  google::protobuf::Struct parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text, &parsed).ok()) << text;
  EXPECT_EQ(parsed.fields().at("cameras").list_value().values_size(), 0);
  EXPECT_EQ(parsed.fields().at("arrival_spread_ns").kind_case(), google::protobuf::Value::kNullValue);
  EXPECT_EQ(parsed.fields().at("at_utc").string_value(), "-");
}

} // namespace
} // namespace polarctl
