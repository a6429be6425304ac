// polarctl's sequence gap detection (client/sequence_gaps.h) on fixed header sequences.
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
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, SequenceEvent::Kind::Lost);
  EXPECT_EQ(e->after_sequence, 1u);
  EXPECT_EQ(e->sequence, 4u);
  EXPECT_EQ(e->missing, 2u);
  EXPECT_EQ(e->text(), "gap: 2 message(s) lost between sequence 1 and 4");
  EXPECT_FALSE(t.check(header(5)));
  auto one = t.check(header(7));
  ASSERT_TRUE(one);
  EXPECT_EQ(one->missing, 1u);
  EXPECT_EQ(t.lost(), 3u) << "lost() sums every gap";
}

TEST(SequenceTracker, ANewPublisherStartIsARestartNotAGap) {
  SequenceTracker t;
  EXPECT_FALSE(t.check(header(50, 1000)));
  auto e = t.check(header(1, 2000));
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, SequenceEvent::Kind::Restarted);
  EXPECT_EQ(e->after_sequence, 50u);
  EXPECT_EQ(e->sequence, 1u);
  EXPECT_EQ(e->missing, 0u);
  EXPECT_EQ(e->text(), "polard restarted (new publisher_start_ns): sequence 1 after 50");
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_FALSE(t.check(header(2, 2000))) << "tracking goes on from the new publisher";
  // A restart is reported even when the numbers happen to continue.
  auto again = t.check(header(3, 3000));
  ASSERT_TRUE(again);
  EXPECT_EQ(again->kind, SequenceEvent::Kind::Restarted);
}

TEST(SequenceTracker, RepeatedOrOlderSequencesGoBackwards) {
  SequenceTracker t;
  EXPECT_FALSE(t.check(header(10)));
  auto repeat = t.check(header(10));
  ASSERT_TRUE(repeat);
  EXPECT_EQ(repeat->kind, SequenceEvent::Kind::Backwards);
  auto older = t.check(header(3));
  ASSERT_TRUE(older);
  EXPECT_EQ(older->kind, SequenceEvent::Kind::Backwards);
  EXPECT_EQ(older->after_sequence, 10u);
  EXPECT_EQ(older->text(), "sequence went back from 10 to 3");
  EXPECT_FALSE(t.check(header(4))) << "3 is the new reference";
  EXPECT_EQ(t.lost(), 0u);
}

} // namespace
} // namespace polarctl
