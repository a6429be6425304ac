#include "core/mosaic_phase.h"


namespace polar {
namespace {
const char *angle_name(FilterAngle a) {
  switch (a) {
  case FilterAngle::Deg0: return "0";
  case FilterAngle::Deg45: return "45";
  case FilterAngle::Deg90: return "90";
  case FilterAngle::Deg135: return "135";
  }
  return "?";
}
} // namespace

std::string MosaicPhase::name() const {
  return std::string(angle_name(filter_at(0, 0))) + "-" + angle_name(filter_at(1, 0)) + "/" +
         angle_name(filter_at(0, 1)) + "-" + angle_name(filter_at(1, 1));
}

Result<MosaicPhase> MosaicPhase::parse(const std::string &text) {
  for (std::uint8_t dy = 0; dy < 2; ++dy)
    for (std::uint8_t dx = 0; dx < 2; ++dx) {
      const MosaicPhase p{dx, dy};
      const std::string numeric = std::to_string(dx) + "," + std::to_string(dy);
      if (text == p.name() || text == numeric)
        return p;
    }
  return Status::error("mosaic phase '" + text +
                       "' is not one of 90-45/135-0, 45-90/0-135, 135-0/90-45, 0-135/45-90 "
                       "(top-left 2x2 cell, row by row) or dx,dy with dx,dy in {0,1}");
}

MosaicPhase MosaicPhase::for_region(int offset_x, int offset_y, int width, int height, bool reverse_x,
                                    bool reverse_y) {
  // Delivered x maps to sensor column offset_x + x, or offset_x + width - 1 - x when
  // reversed; modulo 2 the sign of x does not matter, only the starting column's parity.
  const int first_col = reverse_x ? offset_x + width - 1 : offset_x;
  const int first_row = reverse_y ? offset_y + height - 1 : offset_y;
  return MosaicPhase{std::uint8_t(first_col & 1), std::uint8_t(first_row & 1)};
}

} // namespace polar
