#pragma once
// Where the IMX250MZR's 2x2 polarizer pattern sits in a delivered image.
//
// The sensor's own layout (at even sensor coordinates) is
//   row 0: 90° 45°
//   row 1: 135° 0°
// A delivered image is that pattern shifted by one column when OffsetX is odd, by one
// row when OffsetY is odd, and mirrored by ReverseX/ReverseY. Mirroring a 2-periodic
// pattern is again a shift, so every case is one of four phases: the delivered pixel
// (x, y) carries the filter that the sensor has at ((x + dx) mod 2, (y + dy) mod 2).
#include <array>
#include <cstdint>
#include <string>

#include "core/status.h"

namespace polar {

enum class FilterAngle : std::uint8_t { Deg0 = 0, Deg45 = 1, Deg90 = 2, Deg135 = 3 };

inline constexpr float filter_angle_radians(FilterAngle a) {
  return float(static_cast<int>(a)) * 0.78539816339744830962f; // k * pi/4
}

struct MosaicPhase {
  std::uint8_t dx = 0; // 0 or 1
  std::uint8_t dy = 0; // 0 or 1

  friend bool operator==(const MosaicPhase &, const MosaicPhase &) = default;

  // The filter over delivered pixel (x, y).
  FilterAngle filter_at(int x, int y) const {
    static constexpr std::array<std::array<FilterAngle, 2>, 2> sensor = {{
        {FilterAngle::Deg90, FilterAngle::Deg45},  // sensor row 0
        {FilterAngle::Deg135, FilterAngle::Deg0}}}; // sensor row 1
    return sensor[(y + dy) & 1][(x + dx) & 1];
  }

  // Position (0 or 1 in each axis) of a filter inside each delivered 2x2 cell.
  void position_of(FilterAngle a, int &x, int &y) const {
    for (y = 0; y < 2; ++y)
      for (x = 0; x < 2; ++x)
        if (filter_at(x, y) == a)
          return;
  }

  // Short name of the top-left 2x2 cell, e.g. "90-45/135-0" for the sensor's own phase.
  std::string name() const;
  // Parses name() output or "dx,dy"; the error names the value and the accepted forms.
  static Result<MosaicPhase> parse(const std::string &text);

  // Phase of a read-out window. Reversal is applied to the window as read out (GenICam
  // ReverseX mirrors the delivered image), so the last column of the window comes first.
  static MosaicPhase for_region(int offset_x, int offset_y, int width, int height,
                                bool reverse_x = false, bool reverse_y = false);
  // Phase of the sub-image that starts at (x, y) of an image with this phase.
  MosaicPhase shifted(int x, int y) const {
    return MosaicPhase{std::uint8_t((dx + x) & 1), std::uint8_t((dy + y) & 1)};
  }
};

} // namespace polar
