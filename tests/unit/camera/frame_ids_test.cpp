// Frame ids and their gaps (camera/frame_ids.h): the 16-bit wrap, extended ids, and what a
// gap across sessions is allowed to count.
#include <gtest/gtest.h>

#include "camera/frame_ids.h"

namespace polar::camera {
namespace {

TEST(FrameIds, SkippedIdsAllowForThe16BitWrapThatSkipsZero) {
  EXPECT_EQ(frame_ids_skipped(1, 2), 0u);
  EXPECT_EQ(frame_ids_skipped(10, 15), 4u);
  EXPECT_EQ(frame_ids_skipped(65535, 1), 0u);  // 65535 -> 1: id 0 is reserved, nothing lost
  EXPECT_EQ(frame_ids_skipped(65534, 2), 2u);  // 65535 and 1 lost
  EXPECT_EQ(frame_ids_skipped(5, 5), 0u);      // the same id: not ahead
  EXPECT_EQ(frame_ids_skipped(100, 65000), 0u); // behind (by wrap): not ahead
  EXPECT_EQ(frame_ids_skipped(70000, 70010), 9u);
  EXPECT_EQ(frame_ids_skipped(70010, 70000), 0u);
}

TEST(FrameIdGaps, WithinASessionEverySkippedIdIsALostFrame) {
  FrameIdGaps gaps;
  EXPECT_EQ(gaps.next(65530, 1, 0.0, 0.0), 0u); // the first id: nothing to compare with
  EXPECT_EQ(gaps.next(65531, 1, 0.1, 10.0), 0u);
  EXPECT_EQ(gaps.next(2, 1, 5.0, 0.0), 5u); // 65532..65535, 1; no frame rate needed within a session
  EXPECT_EQ(gaps.next(2, 1, 0.1, 10.0), 0u); // repeated
  EXPECT_EQ(gaps.next(0, 1, 0.1, 10.0), 0u); // no id: ignored, and not remembered
  EXPECT_EQ(gaps.next(4, 1, 0.1, 10.0), 1u);
}

TEST(FrameIdGaps, AcrossSessionsOnlyAGapTheOutageExplainsCounts) {
  FrameIdGaps gaps;
  gaps.next(1000, 1, 0.0, 10.0);
  // 3 s at 10 fps: up to 2 * 30 + 8 = 68 skipped ids are the outage's frames.
  EXPECT_EQ(gaps.next(1031, 2, 3.0, 10.0), 30u);
  // A camera that restarted numbers anew: far ahead of what 1 s explains, not counted.
  EXPECT_EQ(gaps.next(20000, 3, 1.0, 10.0), 0u);
  // Unknown frame rate: nothing is counted across sessions.
  EXPECT_EQ(gaps.next(20010, 4, 1.0, 0.0), 0u);
  // Behind: a restarted camera again, not counted.
  EXPECT_EQ(gaps.next(15000, 5, 1.0, 10.0), 0u);
}

} // namespace
} // namespace polar::camera
