#include "scene/lcd_settings.h"

#include <cmath>
#include <sstream>

namespace polar::scene {
namespace {
std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
} // namespace

std::string LcdRange::describe() const {
  return std::string(min_open ? "(" : "[") + number(min) + ", " + number(max) + "]";
}

bool LcdRange::contains(double v) const {
  return std::isfinite(v) && (min_open ? v > min : v >= min) && v <= max;
}

Status LcdSettings::validate() const {
  const struct {
    const char *field;
    double value;
    LcdRange range;
  } fields[] = {{"alpha_deg", alpha_deg, kLcdAlphaDegRange},
                {"gamma", gamma, kLcdGammaRange},
                {"black", black, kLcdBlackRange},
                {"gain", gain, kLcdGainRange},
                {"ambient", ambient, kLcdAmbientRange}};
  for (const auto &f : fields)
    if (!f.range.contains(f.value))
      return Status::error(std::string("lcd ") + f.field + "=" + number(f.value) + " is outside " +
                           f.range.describe());
  return {};
}

} // namespace polar::scene
