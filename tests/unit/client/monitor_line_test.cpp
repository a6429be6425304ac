// One `polarctl monitor` line (client/monitor_line.h) from fixed status replies.
#include <gtest/gtest.h>

#include "monitor_line.h"

namespace polarctl {
namespace {

polar::v1::StatusReply status() {
  polar::v1::StatusReply s;
  s.set_state(polar::v1::CAMERA_STATE_STREAMING);
  s.set_fps_in(10.0);
  s.set_fps_out(9.46);
  auto *d = s.mutable_drops();
  d->set_incomplete_buffers(3);
  d->set_queue_full(1);
  s.mutable_latency()->set_p50_ns(1'500'000);
  s.mutable_latency()->set_p99_ns(2'340'000);
  s.set_queue_depth(1);
  s.set_queue_capacity(4);
  return s;
}

TEST(MonitorLine, FirstLineHasCumulativeCountsOnly) {
  EXPECT_EQ(monitor_line(status(), nullptr, "12:00:00"),
            "12:00:00 STREAMING fps in 10.0 out 9.5 drops incomplete=3 timeouts=0 underruns=0 errors=0 id_gaps=0 "
            "queue_full=1 processing=0 publish=0 latency p50 1.5 ms p99 2.3 ms queue 1/4");
}

TEST(MonitorLine, LaterLinesMarkWhatIsNew) {
  polar::v1::StatusReply before = status();
  polar::v1::StatusReply now = status();
  now.mutable_drops()->set_incomplete_buffers(5);
  now.mutable_drops()->set_publish_errors(7);
  const std::string line = monitor_line(now, &before, "12:00:01");
  EXPECT_NE(line.find(" incomplete=5(+2) "), std::string::npos) << line;
  EXPECT_NE(line.find(" publish=7(+7) "), std::string::npos) << line;
  EXPECT_NE(line.find(" queue_full=1 "), std::string::npos) << "unchanged: no mark\n" << line;
  // Counters that went down (a daemon restart) are shown without a mark.
  const std::string back = monitor_line(before, &now, "12:00:02");
  EXPECT_NE(back.find(" incomplete=3 "), std::string::npos) << back;
  EXPECT_EQ(back.find("(+"), std::string::npos) << back;
}

TEST(MonitorLine, TheLastErrorShowsOnlyWhileNotStreaming) {
  polar::v1::StatusReply s = status();
  s.set_last_error("no good frame for 1.00 s");
  EXPECT_EQ(monitor_line(s, nullptr, "t").find("no good frame"), std::string::npos);
  s.set_state(polar::v1::CAMERA_STATE_LOST);
  const std::string line = monitor_line(s, nullptr, "t");
  EXPECT_EQ(line.rfind("t LOST fps in", 0), 0u) << line;
  EXPECT_NE(line.find("queue 1/4 (no good frame for 1.00 s)"), std::string::npos) << line;
}

TEST(MonitorLine, ClockTextIsHoursMinutesSeconds) {
  const std::string t = clock_text();
  ASSERT_EQ(t.size(), 8u) << t;
  EXPECT_EQ(t[2], ':');
  EXPECT_EQ(t[5], ':');
}

} // namespace
} // namespace polarctl
