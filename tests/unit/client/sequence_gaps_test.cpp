// polarctl's sequence gap detection (client/sequence_gaps.h) on fixed header sequences.
#include <cstdint>
#include <optional>

#include <gtest/gtest.h>

#include "sequence_gaps.h"

namespace polarctl {
namespace {

polar::v1::FrameHeader header(std::uint64_t sequence, std::uint64_t start_ns = 1000) {
  polar::v1::FrameHeader h;
  h.set_sequence(sequence);
  h.set_publisher_start_ns(start_ns);
  return h;
}

void expect_event(const std::optional<SequenceEvent> &e, SequenceEvent::Kind kind, std::uint64_t after_sequence,
                  std::uint64_t sequence, std::uint64_t missing) {
  ASSERT_TRUE(e.has_value()) << "no event for sequence " << sequence;
  EXPECT_EQ(e->kind, kind);
  EXPECT_EQ(e->after_sequence, after_sequence);
  EXPECT_EQ(e->sequence, sequence);
  EXPECT_EQ(e->missing, missing);
}

TEST(SequenceTracker, InOrderMessagesAreQuiet) {
  SequenceTracker t;
  for (std::uint64_t s = 7; s < 20; ++s)
    EXPECT_FALSE(t.check(header(s))) << s;
  EXPECT_EQ(t.lost(), 0u);
}

TEST(SequenceTracker, TheFirstMessageIsQuietWhateverItsNumber) {
  SequenceTracker t;
  EXPECT_FALSE(t.check(header(123456)));
  EXPECT_FALSE(t.check(header(123457)));
}

TEST(SequenceTracker, GapsCountTheMissingMessages) {
  SequenceTracker t;
  EXPECT_FALSE(t.check(header(1)));
  auto e = t.check(header(4));
  expect_event(e, SequenceEvent::Kind::Lost, 1, 4, 2);
  EXPECT_EQ(e->text(), "gap: 2 message(s) lost between sequence 1 and 4");
  EXPECT_FALSE(t.check(header(5)));
  expect_event(t.check(header(7)), SequenceEvent::Kind::Lost, 5, 7, 1);
  EXPECT_EQ(t.lost(), 3u) << "lost() sums every gap";
}

TEST(SequenceTracker, ANewPublisherStartIsARestartNotAGap) {
  SequenceTracker t;
  EXPECT_FALSE(t.check(header(50, 1000)));
  auto e = t.check(header(1, 2000));
  expect_event(e, SequenceEvent::Kind::Restarted, 50, 1, 0);
  EXPECT_EQ(e->text(), "polard restarted (new publisher_start_ns): sequence 1 after 50");
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_FALSE(t.check(header(2, 2000))) << "tracking goes on from the new publisher";
  // A restart is reported even when the numbers happen to continue.
  expect_event(t.check(header(3, 3000)), SequenceEvent::Kind::Restarted, 2, 3, 0);
}

TEST(SequenceTracker, RepeatedOrOlderSequencesGoBackwards) {
  SequenceTracker t;
  EXPECT_FALSE(t.check(header(10)));
  expect_event(t.check(header(10)), SequenceEvent::Kind::Backwards, 10, 10, 0);
  auto older = t.check(header(3));
  expect_event(older, SequenceEvent::Kind::Backwards, 10, 3, 0);
  EXPECT_EQ(older->text(), "sequence went back from 10 to 3");
  EXPECT_FALSE(t.check(header(4))) << "3 is the new reference";
  EXPECT_EQ(t.lost(), 0u);
}

} // namespace
} // namespace polarctl
