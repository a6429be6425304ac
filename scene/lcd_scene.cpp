#include "scene/lcd_scene.h"

#include <algorithm>
#include <cmath>

#include "scene/builtin_scenes.h"
#include "scene/counter_rng.h"

namespace polar::scene {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr float kTextureContrast = 0.3f; // ambient texture in [1 - c/2, 1 + c/2)
constexpr float kTextureCellPx = 160.0f;
constexpr int kTextureOctaves = 4;

class LcdFrame final : public FrameSampler {
public:
  LcdFrame(const LcdScene &scene, std::shared_ptr<const ScreenState> state) : scene_(scene), state_(std::move(state)) {
    const LcdSettings &s = scene.settings();
    if (!state_)
      return;
    const double a = s.alpha_deg * kPi / 180.0;
    const double ca = std::cos(a), sa = std::sin(a);
    const Homography &h = state_->to_sensor;
    // d = J e up to the factor 1/w: (A - x C, B - y C).
    dir_a_ = h(0, 0) * ca - h(0, 1) * sa;
    dir_b_ = h(1, 0) * ca - h(1, 1) * sa;
    dir_c_ = h(2, 0) * ca - h(2, 1) * sa;
  }

  void sample_row(int y, int x0, int n, const StokesRow &out) const override {
    const LcdSettings &s = scene_.settings();
    const float ambient = float(s.ambient);
    scene_.ambient_texture_row(y, x0, n, out.s0);
    for (int i = 0; i < n; ++i) {
      out.s0[i] *= ambient;
      out.dolp[i] = 0.0f;
      out.cos2a[i] = 1.0f;
      out.sin2a[i] = 0.0f;
    }
    if (!state_)
      return;
    const ImageF &image = state_->image;
    const int iw = image.width(), ih = image.height();
    const Homography &g = state_->to_screen;
    const double py = double(y) + 0.5;
    const float gain = float(s.gain), black = float(s.black), gamma = float(s.gamma);
    const double dy_row = dir_b_ - py * dir_c_;
    for (int i = 0; i < n; ++i) {
      const double px = double(x0 + i) + 0.5;
      const double qw = g(2, 0) * px + g(2, 1) * py + g(2, 2);
      if (!(qw * state_->front_sign > 0.0))
        continue; // the screen's plane behind the camera
      const double u = (g(0, 0) * px + g(0, 1) * py + g(0, 2)) / qw;
      const double v = (g(1, 0) * px + g(1, 1) * py + g(1, 2)) / qw;
      if (!(u >= 0.0 && u < double(iw) && v >= 0.0 && v < double(ih)))
        continue;
      const float value = bilinear(image, u - 0.5, v - 0.5);
      const float screen = gain * (black + (1.0f - black) * std::pow(value, gamma));
      const float s0 = screen + ambient;
      out.s0[i] = s0;
      out.dolp[i] = s0 > 0.0f ? screen / s0 : 0.0f;
      const double dx = dir_a_ - px * dir_c_, dy = dy_row;
      const double r2 = dx * dx + dy * dy;
      out.cos2a[i] = float((dx * dx - dy * dy) / r2);
      out.sin2a[i] = float(-2.0 * dx * dy / r2);
    }
  }

private:
  // Bilinear at (sx, sy) in pixel-index coordinates (pixel i's centre at i), clamped to
  // the image (the edge pixels extend to the screen's border).
  static float bilinear(const ImageF &image, double sx, double sy) {
    const int w = image.width(), h = image.height();
    const double fx = std::floor(sx), fy = std::floor(sy);
    const float tx = float(sx - fx), ty = float(sy - fy);
    const int x0 = std::clamp(int(fx), 0, w - 1), x1 = std::clamp(int(fx) + 1, 0, w - 1);
    const int y0 = std::clamp(int(fy), 0, h - 1), y1 = std::clamp(int(fy) + 1, 0, h - 1);
    const float *r0 = image.row(y0), *r1 = image.row(y1);
    const float top = r0[x0] + (r0[x1] - r0[x0]) * tx;
    const float bottom = r1[x0] + (r1[x1] - r1[x0]) * tx;
    return top + (bottom - top) * ty;
  }

  const LcdScene &scene_;
  const std::shared_ptr<const ScreenState> state_;
  double dir_a_ = 0, dir_b_ = 0, dir_c_ = 0;
};

} // namespace

LcdScene::LcdScene(const SceneConfig &config, const LcdSettings &settings)
    : Scene(config), settings_(settings),
      texture_(hash_words(config.seed, 0x6c6364ULL), kTextureCellPx, kTextureOctaves) {}

void LcdScene::ambient_texture_row(int y, int x0, int n, float *out) const {
  texture_.fill_row(y, x0, n, out);
  for (int i = 0; i < n; ++i)
    out[i] = 1.0f + kTextureContrast * (out[i] - 0.5f);
}

void LcdScene::show_from(std::uint64_t first_index, std::shared_ptr<const ScreenState> state) {
  std::lock_guard lock(mutex_);
  // Keep the last change before first_index (it covers the frames just before) and drop
  // everything at or after it (superseded) and everything earlier (no longer rendered).
  std::vector<Change> kept;
  for (auto &c : changes_)
    if (c.first_index < first_index)
      kept = {c};
  kept.push_back({first_index, std::move(state)});
  changes_ = std::move(kept);
}

std::shared_ptr<const ScreenState> LcdScene::state_at(std::uint64_t index) const {
  std::lock_guard lock(mutex_);
  std::shared_ptr<const ScreenState> state;
  for (const auto &c : changes_)
    if (c.first_index <= index)
      state = c.state;
  return state;
}

std::unique_ptr<FrameSampler> LcdScene::frame(std::uint64_t index) const {
  return std::make_unique<LcdFrame>(*this, state_at(index));
}

Result<std::unique_ptr<LcdScene>> make_lcd_scene(const SceneConfig &config, const LcdSettings &settings) {
  SceneConfig c = config;
  c.name = "lcd";
  auto checked = make_scene(c); // the sensor size checks, and a default-settings scene
  if (!checked)
    return checked.status();
  if (Status st = settings.validate(); !st)
    return st;
  return std::make_unique<LcdScene>(c, settings);
}

std::unique_ptr<Scene> make_default_lcd_scene(const SceneConfig &config) {
  return std::make_unique<LcdScene>(config, LcdSettings{});
}

} // namespace polar::scene
