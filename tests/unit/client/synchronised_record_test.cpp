// The pure parts of polarctl record --trigger (client/synchronised_record.h): the manifest of a
// synchronised recording, and the raw-plane-only TriggerRequest each capture sends. The
// recording itself against real daemons is tests/integration/polarctl_sync_record_test.cpp.
#include <string>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "synchronised_record.h"
#include "trigger_reply.h"

namespace polarctl {
namespace {

CaptureManifest capture(std::uint64_t id, bool miss) {
  CaptureManifest c;
  c.trigger_id = id;
  c.at_host_ns = 1734500000000000000ULL + id;
  CapturedCamera a;
  a.serial = "A";
  a.endpoint = "tcp://a:1";
  a.directory = "A.h5";
  a.frame_id = id * 10;
  a.trigger_id = id;
  a.issued_ns = 1734500000000000000ULL + id;
  c.cameras.push_back(a);
  if (miss)
    c.missed.push_back({"B", "tcp://b:1", "nothing listens"});
  else {
    a.serial = "B", a.endpoint = "tcp://b:1", a.directory = "B.h5", a.issued_ns += 1000;
    c.cameras.push_back(a);
  }
  return c;
}

TEST(RecordManifestJson, EveryCaptureWithItsFilesAndMisses) {
  RecordManifest m;
  m.captures_requested = 3;
  m.interval_s = 0.25;
  m.cameras = {{"A", "tcp://a:1", "A.h5", 2}, {"B", "tcp://b:1", "", 0}};
  m.captures = {capture(7, false), capture(8, true)};
  m.interrupted = true;
  const std::string text = record_manifest_json(m);
  google::protobuf::Struct parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text, &parsed).ok()) << text;
  const auto &f = parsed.fields();
  EXPECT_EQ(f.at("captures_requested").number_value(), 3);
  EXPECT_EQ(f.at("captures_made").number_value(), 2);
  EXPECT_EQ(f.at("interval_s").number_value(), 0.25);
  EXPECT_TRUE(f.at("interrupted").bool_value());
  EXPECT_EQ(f.at("missed_captures").number_value(), 1);
  const auto &cameras = f.at("cameras").list_value().values();
  ASSERT_EQ(cameras.size(), 2);
  EXPECT_EQ(cameras[0].struct_value().fields().at("file").string_value(), "A.h5");
  EXPECT_TRUE(cameras[1].struct_value().fields().at("file").has_null_value());
  const auto &captures = f.at("captures").list_value().values();
  ASSERT_EQ(captures.size(), 2);
  const auto &first = captures[0].struct_value().fields();
  EXPECT_EQ(first.at("capture").number_value(), 1);
  EXPECT_EQ(first.at("trigger_id").number_value(), 7);
  EXPECT_EQ(first.at("issued_spread_ns").number_value(), 1000);
  const auto &c0 = first.at("cameras").list_value().values(0).struct_value().fields();
  EXPECT_EQ(c0.at("file").string_value(), "A.h5");
  EXPECT_EQ(c0.count("directory"), 0u);
  const auto &second = captures[1].struct_value().fields();
  EXPECT_EQ(second.at("capture").number_value(), 2);
  ASSERT_EQ(second.at("missed").list_value().values_size(), 1);
  EXPECT_EQ(second.at("missed").list_value().values(0).struct_value().fields().at("camera").string_value(), "B");
  // 64-bit integers exact in the text.
  EXPECT_NE(text.find("\"at_host_ns\": 1734500000000000008"), std::string::npos) << text;
}

TEST(RecordManifestJson, NoCaptures) {
  RecordManifest m;
  m.captures_requested = 5;
  google::protobuf::Struct parsed;
  const std::string text = record_manifest_json(m);
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text, &parsed).ok()) << text;
  EXPECT_EQ(parsed.fields().at("captures").list_value().values_size(), 0);
  EXPECT_EQ(parsed.fields().at("captures_made").number_value(), 0);
}

TEST(TriggerRequest, PlanesAsAsked) {
  TriggerSettings s;
  s.trigger_id = 3;
  EXPECT_EQ(trigger_request("record", s).trigger().planes_size(), 0) << "polard's default";
  s.planes = {polar::v1::PLANE_KIND_RAW};
  const auto r = trigger_request("record", s);
  ASSERT_EQ(r.trigger().planes_size(), 1);
  EXPECT_EQ(r.trigger().planes(0), polar::v1::PLANE_KIND_RAW);
}

} // namespace
} // namespace polarctl
