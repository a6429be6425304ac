// The camera's share of the wire drop counters (camera/drop_counters.h), as published in
// every header and status reply.
#include <gtest/gtest.h>

#include "camera/drop_counters.h"

namespace polar::camera {
namespace {

TEST(DropCounters, EachCameraCounterLandsInItsWireField) {
  CameraCounters c;
  c.frames_good = 1000; // not a drop
  c.frames_incomplete = 3;
  c.frames_timeout = 5;
  c.frames_mismatch = 7;
  c.frames_other = 11;
  c.frames_dropped = 13;
  c.stream_underruns = 17;
  c.losses = 19; // sessions, not frames: not a drop counter
  c.frames_missing = 31;
  c.frames_rejected = 37;
  v1::DropCounters d;
  d.set_processing_errors(23); // the pipeline's and the publisher's fields stay theirs
  d.set_publish_errors(29);
  fill_camera_drops(c, d);
  EXPECT_EQ(d.incomplete_buffers(), 3u);
  EXPECT_EQ(d.buffer_timeouts(), 5u);
  EXPECT_EQ(d.buffer_errors(), 7u + 11u) << "size mismatches and other failed statuses";
  EXPECT_EQ(d.queue_full(), 13u);
  EXPECT_EQ(d.buffer_underruns(), 17u);
  EXPECT_EQ(d.processing_errors(), 23u);
  EXPECT_EQ(d.publish_errors(), 29u);
  EXPECT_EQ(d.frame_id_gaps(), 31u) << "frames the camera sent that never arrived";
  EXPECT_EQ(d.rejected_frames(), 37u);
}

TEST(DropCounters, ZeroCountersAreZeroFields) {
  v1::DropCounters d;
  d.set_queue_full(99);
  fill_camera_drops(CameraCounters{}, d);
  EXPECT_EQ(d.queue_full(), 0u) << "overwritten, not added to";
  EXPECT_EQ(d.ByteSizeLong(), 0u) << "every field is zero";
}

} // namespace
} // namespace polar::camera
