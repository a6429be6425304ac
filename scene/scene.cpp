#include "scene/scene.h"

#include <array>

#include "scene/builtin_scenes.h"

namespace polar::scene {

namespace {
struct SceneEntry {
  std::string_view name;
  std::string_view description;
  std::unique_ptr<Scene> (*make)(const SceneConfig &);
};

constexpr std::array<SceneEntry, 4> kScenes = {{
    {"spheres",
     "Fresnel-lit spheres (diffuse and specular, n = 1.5) and a cylinder moving and rotating over a textured "
     "wall and floor; sharp occlusion edges in S0, AoLP and DoLP",
     make_spheres_scene},
    {"ramp",
     "rotating-polarizer ramp: AoLP sweeps linearly across x over the full range (with a wrap), rotating with "
     "the frame; DoLP rises from 0 at the top to 0.9 at the bottom; gentle S0 gradient",
     make_ramp_scene},
    {"texture",
     "dead-leaves discs, fine stripes and multi-octave value noise in S0, over Voronoi regions of constant, "
     "linearly ramped and vortex AoLP/DoLP that rotate with the frame",
     make_texture_scene},
    {"lcd",
     "an LCD screen at a pose (a homography) showing an image, polarised at alpha with a gamma response, plus "
     "unpolarised ambient light on a faint texture; what it shows comes from DIR/screen.txt (--lcd-screen DIR)",
     make_default_lcd_scene},
}};

constexpr std::array<std::string_view, kScenes.size()> kNames = [] {
  std::array<std::string_view, kScenes.size()> names{};
  for (std::size_t i = 0; i < kScenes.size(); ++i)
    names[i] = kScenes[i].name;
  return names;
}();
} // namespace

std::span<const std::string_view> scene_names() { return kNames; }

std::string describe_scenes() {
  std::string text;
  for (const auto &s : kScenes)
    text += std::string(s.name) + ": " + std::string(s.description) + "\n";
  return text;
}

double periodic_phase(std::uint64_t frame, std::uint64_t period_frames) {
  return 6.283185307179586 * double(frame % period_frames) / double(period_frames);
}

Result<std::unique_ptr<Scene>> make_scene(const SceneConfig &config) {
  const SceneEntry *entry = nullptr;
  for (const auto &s : kScenes)
    if (s.name == config.name)
      entry = &s;
  if (!entry) {
    std::string known;
    for (const auto &s : kScenes)
      known += (known.empty() ? "" : ", ") + std::string(s.name);
    return Status::error("unknown scene '" + config.name + "' (known scenes: " + known + ")");
  }
  auto check_side = [](const char *field, int value) -> Status {
    if (value < 2 || value > kMaxSensorSide)
      return Status::error("scene " + std::string(field) + "=" + std::to_string(value) + " is outside [2, " +
                           std::to_string(kMaxSensorSide) + "]");
    return {};
  };
  if (Status st = check_side("sensor_width", config.sensor_width); !st)
    return st;
  if (Status st = check_side("sensor_height", config.sensor_height); !st)
    return st;
  return entry->make(config);
}

} // namespace polar::scene
