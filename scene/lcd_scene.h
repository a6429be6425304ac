#pragma once
// "lcd": a planar LCD screen at a pose (a homography screen -> sensor) showing an image,
// emitting light linearly polarised at alpha, with a non-linear response and unpolarised
// ambient light (scene/lcd_settings.h); around it, the ambient light on a fixed
// low-contrast unpolarised texture. The PFADN paper's training-data source, simulated
// (docs/lcd-calibration.md, "Conventions").
//
// At a sensor pixel centre p whose preimage q = H^-1 p lies on the screen ([0, W) x [0, H)
// in screen pixels, on the camera's side of the horizon):
//   value    bilinear in the image at q (edge pixels repeated up to the screen's border),
//   S0       gain * (black + (1 - black) * value^gamma) + ambient, DoLP = screen part / S0,
//   AoLP     of d = J e, J = d(x, y)/d(u, v) of H at q, e = (cos alpha, -sin alpha):
//            cos 2A = (dx^2 - dy^2) / |d|^2, sin 2A = -2 dx dy / |d|^2.
// J's columns are (h_0j - x h_2j, h_1j - y h_2j) / w, so d needs no division per pixel.
//
// What is shown changes over time: show_from(first_index, state) makes frames
// first_index, first_index + 1, ... show `state` (until a later change), and frame(index)
// captures the state of `index` once, so a render in progress is never torn. The fake
// camera calls show_from with the first index it has not asked the renderer for yet, which
// keeps every frame a pure function of its index (scene/lcd_screen_link.h).
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "scene/lcd_screen_file.h"
#include "scene/lcd_settings.h"
#include "scene/scene.h"
#include "scene/value_noise.h"

namespace polar::scene {

class LcdScene final : public Scene {
public:
  // `settings` must have been validated. The screen starts off (ambient light only).
  LcdScene(const SceneConfig &config, const LcdSettings &settings);

  const LcdSettings &settings() const { return settings_; }

  // Frames with index >= first_index show `state` (null: the screen is off). Keeps the
  // state of the frames just before first_index; older changes are forgotten (their
  // frames are no longer rendered). Thread-safe.
  void show_from(std::uint64_t first_index, std::shared_ptr<const ScreenState> state);
  // The state frame `index` shows (null: off). Thread-safe.
  std::shared_ptr<const ScreenState> state_at(std::uint64_t index) const;

  std::unique_ptr<FrameSampler> frame(std::uint64_t index) const override;

  // The ambient texture's factor at sensor pixels (x0 .. x0 + n - 1, y), in [0.85, 1.15).
  void ambient_texture_row(int y, int x0, int n, float *out) const;

private:
  struct Change {
    std::uint64_t first_index;
    std::shared_ptr<const ScreenState> state;
  };
  const LcdSettings settings_;
  const ValueNoise texture_;
  mutable std::mutex mutex_;
  std::vector<Change> changes_; // ascending first_index; guarded by mutex_
};

// Builds the lcd scene (the config checked as make_scene does, the settings validated).
Result<std::unique_ptr<LcdScene>> make_lcd_scene(const SceneConfig &config, const LcdSettings &settings);

} // namespace polar::scene
