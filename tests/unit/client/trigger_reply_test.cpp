// What polarctl prints of a trigger's answer and of polard's trigger status
// (client/trigger_reply.h, client/trigger_status_line.h), and the request it sends.
#include <string>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "trigger_reply.h"
#include "trigger_status_line.h"

namespace polarctl {
namespace {

polar::v1::FrameHeader answer(bool mapped) {
  polar::v1::FrameHeader h;
  h.set_camera_serial("CAM1");
  h.set_frame_id(123);
  h.set_timestamp_ns(1734500000123456789ULL);
  h.set_host_timestamp_ns(1734500000200000000ULL);
  if (mapped) {
    h.mutable_device_time()->set_host_ns(1734500000190000000ULL);
    h.mutable_device_time()->set_uncertainty_ns(35000);
    h.mutable_device_time()->set_source(polar::v1::DeviceTime::SOURCE_ARRIVAL_FIT);
  }
  auto *t = h.mutable_trigger();
  t->set_trigger_id(7);
  t->set_issued_ns(1734500000100000000ULL);
  t->set_acknowledged_ns(1734500000100600000ULL);
  return h;
}

TEST(TriggerLine, FrameIdFirstThenTimes) {
  EXPECT_EQ(trigger_line(answer(false)),
            "trigger 7 -> frame 123 (camera CAM1, timestamp 1734500000123456789 ns, issued "
            "2024-12-18T05:33:20.100000000Z, acknowledged after 0.6 ms)");
  EXPECT_EQ(trigger_line(answer(true)),
            "trigger 7 -> frame 123 (camera CAM1, timestamp 1734500000123456789 ns, device time "
            "1734500000190000000 ns +- 35000 ns, issued 2024-12-18T05:33:20.100000000Z, acknowledged after 0.6 ms)");
  auto h = answer(false);
  h.mutable_trigger()->set_acknowledged_ns(0);
  EXPECT_NE(trigger_line(h).find(", not acknowledged)"), std::string::npos) << trigger_line(h);
}

TEST(TriggerJson, OneObjectWithExactIntegers) {
  for (bool mapped : {false, true}) {
    const std::string text = trigger_json(answer(mapped));
    EXPECT_EQ(text.find('\n'), std::string::npos);
    google::protobuf::Struct parsed;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text, &parsed).ok()) << text;
    const auto &f = parsed.fields();
    EXPECT_EQ(f.at("frame_id").number_value(), 123);
    EXPECT_EQ(f.at("trigger_id").number_value(), 7);
    EXPECT_EQ(f.at("camera_serial").string_value(), "CAM1");
    EXPECT_NE(text.find("\"timestamp_ns\": 1734500000123456789,"), std::string::npos) << text;
    EXPECT_NE(text.find("\"host_timestamp_ns\": 1734500000200000000,"), std::string::npos) << text;
    EXPECT_NE(text.find("\"issued_ns\": 1734500000100000000,"), std::string::npos) << text;
    EXPECT_NE(text.find("\"acknowledged_ns\": 1734500000100600000}"), std::string::npos) << text;
    if (mapped)
      EXPECT_NE(text.find("\"device_time\": {\"host_ns\": 1734500000190000000, \"uncertainty_ns\": 35000, "
                          "\"source\": \"ARRIVAL_FIT\"}"),
                std::string::npos)
          << text;
    else
      EXPECT_EQ(f.at("device_time").kind_case(), google::protobuf::Value::kNullValue) << text;
  }
}

TEST(TriggerRequest, CarriesTheSettings) {
  TriggerSettings s{42, 1734500000000000000ULL, std::chrono::milliseconds(60000), true, {}};
  const auto r = trigger_request("trigger", s);
  ASSERT_TRUE(r.has_trigger());
  EXPECT_EQ(r.trigger().trigger_id(), 42u);
  EXPECT_EQ(r.trigger().at_host_ns(), 1734500000000000000ULL);
  EXPECT_EQ(r.trigger().timeout_ms(), 30000u) << "polard's limit";
  EXPECT_TRUE(r.trigger().header_only());
  EXPECT_EQ(r.trigger().planes_size(), 0) << "polard's default planes";
  EXPECT_EQ(r.client(), "polarctl trigger");
}

TEST(TriggerReplyWait, LeadThenTimeoutThenTransfer) {
  TriggerSettings s{1, 10'000'000'000ULL, std::chrono::milliseconds(2000), false, {}};
  using std::chrono::milliseconds;
  EXPECT_EQ(trigger_reply_wait(s, 9'500'000'000ULL, milliseconds(15000)), milliseconds(500 + 2000 + 15000));
  EXPECT_EQ(trigger_reply_wait(s, 11'000'000'000ULL, milliseconds(100)), milliseconds(2100)) << "late: no lead";
  s.at_host_ns = 0;
  EXPECT_EQ(trigger_reply_wait(s, 9'500'000'000ULL, milliseconds(0)), milliseconds(2000));
}

TEST(TriggerMismatch, NamesBothIds) {
  EXPECT_EQ(trigger_mismatch(answer(false), 7), "");
  EXPECT_EQ(trigger_mismatch(answer(false), 8), "the reply answers trigger 7, not trigger 8");
}

TEST(TriggerStatusLine, ModeSourceCountsAndLastFrame) {
  polar::v1::TriggerStatus t;
  t.set_mode("software");
  t.set_source("Software");
  t.set_waiting(true);
  t.set_triggers_sent(12);
  t.set_triggers_answered(11);
  t.set_triggers_missed(1);
  t.set_seconds_since_frame(0.43);
  EXPECT_EQ(trigger_status_line(t),
            "trigger     software (Software), waiting, 12 sent, 11 answered, 1 missed, last frame 0.4 s ago");
  t.set_waiting(false);
  t.set_seconds_since_frame(-1);
  EXPECT_EQ(trigger_status_line(t),
            "trigger     software (Software), not waiting, 12 sent, 11 answered, 1 missed, no frame yet");
  polar::v1::TriggerStatus free_running;
  free_running.set_mode("free");
  free_running.set_seconds_since_frame(0.1);
  EXPECT_EQ(trigger_status_line(free_running), "trigger     free, 0 sent, 0 answered, 0 missed, last frame 0.1 s ago");
}

} // namespace
} // namespace polarctl
