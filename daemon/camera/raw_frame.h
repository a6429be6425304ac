#pragma once
// One good frame as the camera delivered it (raw mosaic bytes, not decoded) and the
// metadata that travels with it through the pipeline.
#include <cstdint>
#include <vector>

#include "core/mosaic_phase.h"
#include "core/pixel_format.h"

namespace polar::camera {

// The read-out window and format as read back from the camera (not as configured).
struct FrameGeometry {
  int width = 0, height = 0;
  int offset_x = 0, offset_y = 0;
  bool reverse_x = false, reverse_y = false;
  const PixelFormatInfo *format = nullptr; // one of supported_pixel_formats()
  MosaicPhase phase;                       // MosaicPhase::for_region of the values above

  friend bool operator==(const FrameGeometry &, const FrameGeometry &) = default;
};

struct RawFrame {
  std::uint64_t frame_id = 0;          // the transport's id (GVSP block id: 16 bit on GigE Vision 1.x)
  std::uint64_t sequence = 0;          // good frames delivered by this supervisor, 1, 2, ... (never reset)
  std::uint64_t session = 0;           // camera sessions opened so far; changes on each (re)open
  std::uint64_t timestamp_ns = 0;      // device timestamp (camera clock)
  std::uint64_t host_timestamp_ns = 0; // host wall clock (CLOCK_REALTIME) when the frame completed
  FrameGeometry geometry;
  double exposure_us = 0.0; // settings in force (read back from the camera), 0 if unavailable
  double gain_db = 0.0;
  // image_bytes(*geometry.format, width, height) bytes; any transport padding removed.
  // Its capacity is reused from frame to frame, see FrameQueue.
  std::vector<std::uint8_t> data;
};

} // namespace polar::camera
