// "ramp": what a rotating polarizer in front of a grey card would show, made into a
// calibration chart. AoLP depends only on x (one and a quarter turns across the
// sensor, so there is always a wrap from +pi/2 to -pi/2 inside the image), DoLP only on
// y, and S0 is a gentle plane. Every pixel's truth is analytic.
#include <cmath>
#include <vector>

#include "scene/builtin_scenes.h"

namespace polar::scene {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kTurnsAcross = 1.25;          // AoLP range swept across the width, in units of pi
constexpr std::uint64_t kRotationPeriod = 360; // frames per half turn of AoLP (0.5 degree per frame)
constexpr float kMaxDolp = 0.9f;

class RampFrame final : public FrameSampler {
public:
  RampFrame(int width, int height, std::uint64_t seed, std::uint64_t frame) : height_(height) {
    // The seed sets the starting angle so that different seeds give different charts.
    const double start = kPi * double(seed % 1000) / 1000.0;
    const double rotation = 0.5 * periodic_phase(frame, kRotationPeriod);
    cos2a_.resize(std::size_t(width));
    sin2a_.resize(std::size_t(width));
    s0_x_.resize(std::size_t(width));
    for (int x = 0; x < width; ++x) {
      const double u = (double(x) + 0.5) / double(width);
      const double aolp = -0.5 * kPi + kPi * kTurnsAcross * u + start + rotation;
      cos2a_[std::size_t(x)] = float(std::cos(2.0 * aolp));
      sin2a_[std::size_t(x)] = float(std::sin(2.0 * aolp));
      s0_x_[std::size_t(x)] = float(0.7 + 0.2 * u);
    }
  }

  void sample_row(int y, int x0, int n, const StokesRow &out) const override {
    const float v = (float(y) + 0.5f) / float(height_);
    const float dolp = kMaxDolp * v;
    const float s0_y = 0.1f * (1.0f - v); // S0 <= 1, so I_theta <= 0.5 * 1 * 1.9 < 1
    const float *c = cos2a_.data() + x0;
    const float *s = sin2a_.data() + x0;
    const float *s0x = s0_x_.data() + x0;
    for (int i = 0; i < n; ++i) {
      out.s0[i] = s0x[i] + s0_y;
      out.dolp[i] = dolp;
      out.cos2a[i] = c[i];
      out.sin2a[i] = s[i];
    }
  }

private:
  int height_;
  std::vector<float> cos2a_, sin2a_, s0_x_; // per sensor column, for this frame
};

class RampScene final : public Scene {
public:
  explicit RampScene(const SceneConfig &config) : Scene(config) {}
  std::unique_ptr<FrameSampler> frame(std::uint64_t index) const override {
    return std::make_unique<RampFrame>(sensor_width(), sensor_height(), seed(), index);
  }
};

} // namespace

std::unique_ptr<Scene> make_ramp_scene(const SceneConfig &config) { return std::make_unique<RampScene>(config); }

} // namespace polar::scene
