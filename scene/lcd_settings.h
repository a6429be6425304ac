#pragma once
// How the simulated LCD screen emits light (the "lcd" scene, scene/lcd_scene.h), in the
// units of scene.h. A screen pixel of value p in [0, 1] emits
//   S0_screen = gain * (black + (1 - black) * p^gamma),
// linearly polarised at alpha_deg (screen coordinates, from +u towards -v); an unpolarised
// ambient S0 `ambient` adds everywhere (outside the screen times a fixed texture).
// Ranges and defaults are those of the --lcd-* options (tests/fake-camera/README.md).
#include <string>

#include "core/status.h"

namespace polar::scene {

struct LcdRange {
  double min, max;
  bool min_open; // (min, max] instead of [min, max]
  // "[0, 1]" or "(0, 4]"
  std::string describe() const;
  bool contains(double v) const;
};

inline constexpr LcdRange kLcdAlphaDegRange{-180.0, 180.0, false};
inline constexpr LcdRange kLcdGammaRange{0.1, 10.0, false};
inline constexpr LcdRange kLcdBlackRange{0.0, 0.99, false};
inline constexpr LcdRange kLcdGainRange{0.0, 4.0, true};
inline constexpr LcdRange kLcdAmbientRange{0.0, 1.0, false};

struct LcdSettings {
  double alpha_deg = 30.0; // polarisation direction on the screen
  double gamma = 2.2;      // screen response exponent
  double black = 0.02;     // emission of p = 0 relative to p = 1
  double gain = 0.8;       // S0 of a white screen pixel
  double ambient = 0.05;   // unpolarised S0 added everywhere

  // Error naming the field, its value and the accepted range when one is outside it or
  // not finite.
  Status validate() const;
};

} // namespace polar::scene
