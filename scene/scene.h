#pragma once
// Synthetic polarization scenes with exact ground truth, for the fake camera, accuracy
// tests, the demo and benchmarks (the daemon itself never links this).
//
// A scene is a deterministic function of (name, seed, sensor size, frame index) evaluated
// at the centres of SENSOR pixels, so the truth of any delivered region of interest is
// the matching crop of the full sensor's, and the truth of any received frame can be
// recomputed from its frame index.
//
// Units (those of docs/architecture.md, "Units"):
//   S0   normalised radiance: a pixel behind filter theta sees
//        I_theta = 0.5 * S0 * (1 + DoLP * cos(2 * (AoLP - theta))), in [0, 1] of full scale
//        before exposure scaling (every scene keeps I_theta <= 1, so S0 stays below ~1.6);
//   AoLP radians in [-pi/2, pi/2) (float sense), measured from the 0 degree filter axis
//        (sensor +x) counter-clockwise as the image is displayed, i.e. towards sensor -y;
//   DoLP in [0, 1].
//
// Typical use (see scene/render.h for the rest):
//   auto scene = polar::scene::make_scene({.name = "spheres", .seed = 7});
//   if (!scene) { report(scene.message()); }
//   polar::scene::Truth truth;
//   polar::ImageF mosaic;
//   Status st = polar::scene::render_frame(**scene, frame_index, region, {}, mosaic, &truth);
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "core/status.h"
#include "scene/sensor_region.h"

namespace polar::scene {

// Polarization of a run of pixels in the form the renderer wants: S0, DoLP and the unit
// vector (cos 2*AoLP, sin 2*AoLP). Turning it into a mosaic needs no trigonometry
// (I_0 = S0/2 (1 + DoLP cos2a), I_45 = S0/2 (1 + DoLP sin2a), ...).
struct StokesRow {
  float *s0;
  float *dolp;
  float *cos2a;
  float *sin2a;
};

// One frame of a scene: the per-frame constants (object poses, rotation angles) already
// worked out. Const and thread-safe; must not outlive the Scene that made it.
class FrameSampler {
public:
  virtual ~FrameSampler() = default;
  // Sensor pixels (x0 .. x0 + n - 1, y), sampled at their centres (x + 0.5, y + 0.5).
  // Precondition: the run lies inside the sensor.
  virtual void sample_row(int y, int x0, int n, const StokesRow &out) const = 0;
};

struct SceneConfig {
  std::string name = "spheres";
  std::uint64_t seed = 0;
  // Geometry is laid out relative to the sensor (objects scale with it); textures keep
  // their size in pixels. A smaller sensor makes a cheap scene for tests.
  int sensor_width = kSensorWidth;
  int sensor_height = kSensorHeight;
};

// Largest sensor side accepted (bounds the memory of precomputed textures).
inline constexpr int kMaxSensorSide = 16384;

class Scene {
public:
  virtual ~Scene() = default;
  Scene(const Scene &) = delete;
  Scene &operator=(const Scene &) = delete;

  const std::string &name() const { return config_.name; }
  std::uint64_t seed() const { return config_.seed; }
  int sensor_width() const { return config_.sensor_width; }
  int sensor_height() const { return config_.sensor_height; }
  const SceneConfig &config() const { return config_; }

  // The state of frame `index` (cheap: a few microseconds). Thread-safe.
  virtual std::unique_ptr<FrameSampler> frame(std::uint64_t index) const = 0;

protected:
  explicit Scene(SceneConfig config) : config_(std::move(config)) {}

private:
  SceneConfig config_;
};

// Names make_scene accepts, in a stable order: "spheres", "ramp", "texture", "lcd" (make_scene
// gives the lcd scene its default settings with the screen off; scene/lcd_scene.h for the rest).
std::span<const std::string_view> scene_names();
// One line per scene: "name: what it shows" (for --help texts).
std::string describe_scenes();

// Builds a scene. Static textures are precomputed here (tens of milliseconds for a full
// sensor), so build once and render many frames. Errors name the bad field: an unknown
// scene name (listing the known ones) or a sensor size outside [2, kMaxSensorSide].
Result<std::unique_ptr<Scene>> make_scene(const SceneConfig &config);

} // namespace polar::scene
