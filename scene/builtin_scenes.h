#pragma once
// Constructors of the built-in scenes, for make_scene (scene.cpp). The config has been
// validated and its name is the scene's own.
#include <memory>

#include "scene/scene.h"

namespace polar::scene {

std::unique_ptr<Scene> make_spheres_scene(const SceneConfig &config);
std::unique_ptr<Scene> make_ramp_scene(const SceneConfig &config);
std::unique_ptr<Scene> make_texture_scene(const SceneConfig &config);
// The lcd scene with default settings and the screen off (scene/lcd_scene.h has the rest).
std::unique_ptr<Scene> make_default_lcd_scene(const SceneConfig &config);

// Angle of a periodic motion: 2*pi * (frame mod period) / period, exact for any frame
// index (no precision loss at large indices), so every motion repeats exactly.
double periodic_phase(std::uint64_t frame, std::uint64_t period_frames);

} // namespace polar::scene
