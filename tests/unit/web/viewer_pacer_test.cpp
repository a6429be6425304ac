// The live view's per-viewer pacing (web/viewer_pacer.h, web/rate_gate.h): a picture only
// after the previous one was taken, at most max_fps, the newest replacing the one held, and
// a part unwritten for the stall timeout.
#include <gtest/gtest.h>

#include "web/rate_gate.h"
#include "web/viewer_pacer.h"

namespace polar::web {
namespace {

using namespace std::chrono_literals;
using Clock = ViewerPacer::Clock;
using Offer = ViewerPacer::Offer;

TEST(ViewerPacerTest, FirstPictureGoesAtOnce) {
  ViewerPacer p(10, 5s);
  const auto t = Clock::time_point(100s);
  EXPECT_EQ(p.offer(t), Offer::Send);
  p.sent(t);
  EXPECT_TRUE(p.writing());
  EXPECT_FALSE(p.holding());
}

TEST(ViewerPacerTest, NothingNewWhileThePreviousPartIsInWriting) {
  ViewerPacer p(10, 5s);
  auto t = Clock::time_point(100s);
  p.sent(t);
  t += 1s; // long past the interval, but the viewer has not taken the part
  EXPECT_EQ(p.offer(t), Offer::Held);
  EXPECT_FALSE(p.due(t));
  EXPECT_EQ(p.offer(t), Offer::Replaced); // the newest replaces the held one: one skip
  EXPECT_EQ(p.offer(t), Offer::Replaced);
  p.taken();
  EXPECT_TRUE(p.due(t));
  p.sent(t);
  EXPECT_FALSE(p.holding());
}

TEST(ViewerPacerTest, AtMostMaxFps) {
  ViewerPacer p(10, 5s); // 100 ms apart
  auto t = Clock::time_point(100s);
  p.sent(t);
  p.taken();
  EXPECT_EQ(p.offer(t + 50ms), Offer::Held); // taken, but too early
  EXPECT_FALSE(p.due(t + 60ms));
  EXPECT_TRUE(p.due(t + 80ms)); // a quarter interval early is camera jitter, not a faster rate
  // Over a long run at a 100 Hz offer rate a viewer that takes everything gets 10/s.
  ViewerPacer q(10, 5s);
  int sent = 0;
  for (int ms = 0; ms < 10000; ms += 10) {
    const auto now = t + std::chrono::milliseconds(ms);
    if (q.writing())
      q.taken();
    if (q.offer(now) == Offer::Send || q.due(now)) {
      q.sent(now);
      ++sent;
    }
  }
  EXPECT_GE(sent, 99);
  EXPECT_LE(sent, 101);
}

TEST(ViewerPacerTest, StalledOnlyWhileAPartWaitsLongerThanTheTimeout) {
  ViewerPacer p(10, 2s);
  auto t = Clock::time_point(100s);
  EXPECT_FALSE(p.stalled(t + 1h)); // never sent anything: waiting for pictures is not a stall
  p.sent(t);
  EXPECT_FALSE(p.stalled(t + 2s));
  EXPECT_TRUE(p.stalled(t + 2s + 1ms));
  p.taken();
  EXPECT_FALSE(p.stalled(t + 1h)); // taken: idle between pictures is fine
}

TEST(RateGateTest, NoCreditIsBankedWhileIdle) {
  RateGate g(10);
  auto t = Clock::time_point(100s);
  EXPECT_TRUE(g.ready(t));
  g.take(t);
  EXPECT_FALSE(g.ready(t + 10ms));
  t += 10s; // idle
  EXPECT_TRUE(g.ready(t));
  g.take(t);
  EXPECT_FALSE(g.ready(t + 1ms)); // no burst after idling
  EXPECT_TRUE(g.ready(t + 99ms));
}

TEST(RateGateTest, JitteredFramesAtTheRateAreAllTaken) {
  RateGate g(10);
  auto t = Clock::time_point(100s);
  int taken = 0;
  for (int i = 0; i < 100; ++i) {
    const auto now = t + std::chrono::milliseconds(100 * i + (i % 2 ? -5 : 5)); // ±5 ms
    if (g.ready(now)) {
      g.take(now);
      ++taken;
    }
  }
  EXPECT_EQ(taken, 100);
}

} // namespace
} // namespace polar::web
