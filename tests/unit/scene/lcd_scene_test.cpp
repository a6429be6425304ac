// The lcd scene (scene/lcd_scene.h): where the screen's pixels land (H), the projected
// polarisation angle against the documented formula (docs/lcd-calibration.md, "Conventions";
// rotated, tilted and identity H), the radiance formula, the ambient surround, and which frames
// show which state.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>

#include "lcd_test_support.h"
#include "scene/lcd_scene.h"
#include "scene/render.h"

namespace polar::scene {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kW = 160, kH = 128; // sensor

std::unique_ptr<LcdScene> make_lcd(const LcdSettings &settings = {}) {
  auto scene = make_lcd_scene({.name = "lcd", .seed = 3, .sensor_width = kW, .sensor_height = kH}, settings);
  EXPECT_TRUE(scene.ok()) << scene.message();
  return scene.ok() ? std::move(scene).value() : nullptr;
}

// A screen state made in memory (the file side is tested in lcd_screen_file_test).
std::shared_ptr<const ScreenState> state_of(const ImageF &image, const std::array<double, 9> &h,
                                            std::uint64_t version = 1) {
  auto s = std::make_shared<ScreenState>();
  s->version = version;
  s->image = image;
  s->to_sensor.m = h;
  s->to_screen = *s->to_sensor.inverse();
  s->front_sign = s->to_sensor.w_at(0.5 * image.width(), 0.5 * image.height()) > 0 ? 1.0 : -1.0;
  return s;
}

ImageF constant_image(int w, int h, float value) {
  ImageF image(w, h);
  for (std::size_t i = 0; i < image.size(); ++i)
    image.data()[i] = value;
  return image;
}

Truth truth_of(const Scene &scene, std::uint64_t frame = 0) {
  Truth t;
  EXPECT_TRUE(render_truth(scene, frame, SensorRegion::full(kW, kH), t).ok());
  return t;
}

std::array<double, 2> apply(const std::array<double, 9> &h, double u, double v) {
  const double w = h[6] * u + h[7] * v + h[8];
  return {(h[0] * u + h[1] * v + h[2]) / w, (h[3] * u + h[4] * v + h[5]) / w};
}

// The documented AoLP at a sensor point, from H by numerical differentiation (independent of
// the scene's closed form): d = J e, AoLP = atan2(-d_y, d_x) folded into [-pi/2, pi/2).
double documented_aolp(const std::array<double, 9> &h, double x, double y, double alpha_deg) {
  Homography hh;
  hh.m = h;
  const Homography g = *hh.inverse();
  const double qw = g.m[6] * x + g.m[7] * y + g.m[8];
  const double u = (g.m[0] * x + g.m[1] * y + g.m[2]) / qw, v = (g.m[3] * x + g.m[4] * y + g.m[5]) / qw;
  const double eps = 1e-4;
  const auto pu = apply(h, u + eps, v), mu = apply(h, u - eps, v), pv = apply(h, u, v + eps), mv = apply(h, u, v - eps);
  const double j00 = (pu[0] - mu[0]) / (2 * eps), j10 = (pu[1] - mu[1]) / (2 * eps);
  const double j01 = (pv[0] - mv[0]) / (2 * eps), j11 = (pv[1] - mv[1]) / (2 * eps);
  const double a = alpha_deg * kPi / 180.0;
  const double dx = j00 * std::cos(a) - j01 * std::sin(a), dy = j10 * std::cos(a) - j11 * std::sin(a);
  double aolp = std::atan2(-dy, dx);
  while (aolp >= kPi / 2)
    aolp -= kPi;
  while (aolp < -kPi / 2)
    aolp += kPi;
  return aolp;
}

double axis_difference(double a, double b) {
  double d = std::fmod(std::fabs(a - b), kPi);
  return std::min(d, kPi - d);
}

TEST(LcdScene, IsListedAndMadeWithDefaultsByMakeScene) {
  bool listed = false;
  for (auto n : scene_names())
    listed |= n == "lcd";
  EXPECT_TRUE(listed);
  EXPECT_NE(describe_scenes().find("lcd: "), std::string::npos);
  auto scene = make_scene({.name = "lcd", .sensor_width = 32, .sensor_height = 16});
  ASSERT_TRUE(scene.ok()) << scene.message();
  EXPECT_EQ((*scene)->name(), "lcd");
}

TEST(LcdScene, SettingsOutsideTheirRangesNameTheFieldAndRange) {
  const struct {
    LcdSettings settings;
    const char *needle;
  } bad[] = {{{.alpha_deg = 181}, "alpha_deg=181 is outside [-180, 180]"},
             {{.gamma = 0.05}, "gamma=0.05 is outside [0.1, 10]"},
             {{.black = 1.0}, "black=1 is outside [0, 0.99]"},
             {{.gain = 0.0}, "gain=0 is outside (0, 4]"},
             {{.ambient = -0.1}, "ambient=-0.1 is outside [0, 1]"},
             {{.gamma = NAN}, "gamma=nan"}};
  for (const auto &b : bad) {
    auto scene = make_lcd_scene({.name = "lcd", .sensor_width = 16, .sensor_height = 16}, b.settings);
    ASSERT_FALSE(scene.ok()) << b.needle;
    EXPECT_NE(scene.message().find(b.needle), std::string::npos) << scene.message();
  }
  EXPECT_FALSE(make_lcd_scene({.name = "lcd", .sensor_width = 1}, {}).ok());
}

TEST(LcdScene, OffScreenIsAmbientOnAFaintUnpolarisedTexture) {
  auto scene = make_lcd();
  const Truth t = truth_of(*scene);
  float lo = 1e9f, hi = -1e9f;
  for (std::size_t i = 0; i < t.s0.size(); ++i) {
    ASSERT_EQ(t.dolp.data()[i], 0.0f);
    lo = std::min(lo, t.s0.data()[i]);
    hi = std::max(hi, t.s0.data()[i]);
  }
  EXPECT_GE(lo, 0.05f * 0.85f);
  EXPECT_LT(hi, 0.05f * 1.15f);
  EXPECT_GT(hi - lo, 0.05f * 0.05f) << "a texture, not a constant";
  // Fixed by the seed: the same on every frame and for another scene with that seed.
  auto again = make_lcd();
  const Truth t2 = truth_of(*again, 99);
  EXPECT_EQ(std::memcmp(t.s0.data(), t2.s0.data(), t.s0.bytes()), 0);
}

TEST(LcdScene, AScreenPixelsValueLandsWhereTheHomographyPutsIt) {
  // gamma 1, black 0: S0 = gain * value + ambient, so the truth reads back the sampled value.
  const LcdSettings settings{.alpha_deg = 0, .gamma = 1.0, .black = 0.0, .gain = 0.8, .ambient = 0.0};
  auto scene = make_lcd(settings);
  // An image linear in u and v (bilinear sampling reproduces it exactly between pixel
  // centres) under a perspective H.
  const int iw = 64, ih = 48;
  ImageF image(iw, ih);
  for (int j = 0; j < ih; ++j)
    for (int i = 0; i < iw; ++i)
      image.at(i, j) = float(0.1 + 0.6 * (i + 0.5) / iw + 0.25 * (j + 0.5) / ih);
  const std::array<double, 9> h = {1.6, 0.25, 20.0, -0.15, 1.7, 12.0, 0.0012, 0.0008, 1.0};
  scene->show_from(0, state_of(image, h));
  const Truth t = truth_of(*scene);
  Homography hh;
  hh.m = h;
  const Homography g = *hh.inverse();
  int inside = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double qw = g.m[6] * px + g.m[7] * py + g.m[8];
      const double u = (g.m[0] * px + g.m[1] * py + g.m[2]) / qw, v = (g.m[3] * px + g.m[4] * py + g.m[5]) / qw;
      const bool on_screen = u >= 0 && u < iw && v >= 0 && v < ih;
      EXPECT_EQ(t.dolp.at(x, y) > 0.5f, on_screen) << x << "," << y;
      if (!on_screen || u < 0.5 || v < 0.5 || u > iw - 0.5 || v > ih - 0.5)
        continue; // the border half-pixel repeats the edge pixel
      ++inside;
      const double value = 0.1 + 0.6 * u / iw + 0.25 * v / ih;
      ASSERT_NEAR(t.s0.at(x, y), 0.8 * value, 2e-6) << x << "," << y;
    }
  EXPECT_GT(inside, 3000);
  // One screen pixel's centre: the sensor pixel H puts it in shows exactly that pixel's value.
  const auto p = apply(h, 30.5, 20.5);
  const int sx = int(std::floor(p[0])), sy = int(std::floor(p[1]));
  EXPECT_NEAR(t.s0.at(sx, sy), 0.8 * image.at(30, 20), 0.8 * 0.6 / iw * 2.0);
}

TEST(LcdScene, TranslatedScreenShowsEachPixelAtItsPlace) {
  const LcdSettings settings{.alpha_deg = 0, .gamma = 1.0, .black = 0.0, .gain = 1.0, .ambient = 0.0};
  auto scene = make_lcd(settings);
  ImageF image = constant_image(8, 6, 0.0f);
  image.at(3, 2) = 1.0f;
  // A whole-pixel shift maps screen pixel centres to sensor pixel centres exactly.
  scene->show_from(0, state_of(image, {1, 0, 40, 0, 1, 30, 0, 0, 1}));
  const Truth t = truth_of(*scene);
  for (int y = 30; y < 36; ++y)
    for (int x = 40; x < 48; ++x)
      EXPECT_EQ(t.s0.at(x, y), (x == 43 && y == 32) ? 1.0f : 0.0f) << x << "," << y;
  EXPECT_EQ(t.dolp.at(39, 32), 0.0f); // beside the screen: ambient (0 here), unpolarised
  EXPECT_EQ(t.dolp.at(48, 32), 0.0f);
}

TEST(LcdScene, IdentityHomographyGivesAolpAlpha) {
  for (double alpha : {30.0, -50.0, 0.0, 89.0, 120.0, -180.0}) {
    auto scene = make_lcd({.alpha_deg = alpha});
    scene->show_from(0, state_of(constant_image(kW, kH, 0.7f), {1, 0, 0, 0, 1, 0, 0, 0, 1}));
    const Truth t = truth_of(*scene);
    double want = alpha * kPi / 180.0;
    while (want >= kPi / 2)
      want -= kPi;
    while (want < -kPi / 2)
      want += kPi;
    double worst = 0;
    for (std::size_t i = 0; i < t.aolp.size(); ++i)
      worst = std::max(worst, axis_difference(t.aolp.data()[i], want));
    EXPECT_LT(worst, 1e-6) << "alpha " << alpha;
    EXPECT_GE(t.aolp.at(5, 5), -kPi / 2);
    EXPECT_LT(t.aolp.at(5, 5), kPi / 2);
  }
}

TEST(LcdScene, AolpFollowsTheProjectedPolarisationForRotatedAndTiltedScreens) {
  const double theta = 25.0 * kPi / 180.0;
  const double c = std::cos(theta), s = std::sin(theta);
  // Rotated in the image by +25 degrees as displayed (counter-clockwise: towards -y), plus
  // a shift: AoLP = alpha + 25 degrees.
  const std::array<double, 9> rotated = {c, s, 40, -s, c, 60, 0, 0, 1};
  // Tilted: strong perspective, so the AoLP varies across the screen.
  const std::array<double, 9> tilted = {0.9, 0.35, 15, -0.1, 1.2, 8, 0.004, -0.0025, 1};
  for (const auto &h : {rotated, tilted}) {
    const double alpha = 30.0;
    auto scene = make_lcd({.alpha_deg = alpha});
    scene->show_from(0, state_of(constant_image(120, 90, 0.8f), h));
    const Truth t = truth_of(*scene);
    double worst = 0, lo = 10, hi = -10;
    int on = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        if (t.dolp.at(x, y) < 0.5f)
          continue;
        ++on;
        const double want = documented_aolp(h, x + 0.5, y + 0.5, alpha);
        worst = std::max(worst, axis_difference(t.aolp.at(x, y), want));
        lo = std::min(lo, double(t.aolp.at(x, y)));
        hi = std::max(hi, double(t.aolp.at(x, y)));
      }
    EXPECT_GT(on, 2000);
    EXPECT_LT(worst, 2e-5) << "max AoLP error (rad)";
    if (h == rotated) {
      EXPECT_NEAR(lo, (alpha + 25.0) * kPi / 180.0, 2e-5);
      EXPECT_NEAR(hi, (alpha + 25.0) * kPi / 180.0, 2e-5);
    } else {
      EXPECT_GT(hi - lo, 5.0 * kPi / 180.0) << "a tilted screen's AoLP varies";
    }
  }
}

TEST(LcdScene, RadianceFollowsTheScreenResponseAndAmbient) {
  const LcdSettings settings{.alpha_deg = 10, .gamma = 2.4, .black = 0.05, .gain = 0.7, .ambient = 0.08};
  for (float p : {0.0f, 0.25f, 40000.0f / 65535.0f, 1.0f}) {
    auto scene = make_lcd(settings);
    scene->show_from(0, state_of(constant_image(kW, kH, p), {1, 0, 0, 0, 1, 0, 0, 0, 1}));
    const Truth t = truth_of(*scene);
    const double screen = 0.7 * (0.05 + 0.95 * std::pow(double(p), 2.4));
    const double s0 = screen + 0.08;
    for (auto [x, y] : {std::pair{0, 0}, std::pair{77, 31}, std::pair{kW - 1, kH - 1}}) {
      EXPECT_NEAR(t.s0.at(x, y), s0, 1e-6) << p;
      EXPECT_NEAR(t.dolp.at(x, y), screen / s0, 1e-6) << p;
    }
  }
}

TEST(LcdScene, AStrongPerspectiveShowsTheScreenOnlyWhereItsPointsProject) {
  auto scene = make_lcd();
  // w = 1 + 0.01 u: the screen's plane reaches the horizon at sensor x = 100; sensor points
  // beyond it back-project outside the screen (and beyond the horizon) and must not show it.
  const std::array<double, 9> h = {1, 0, 0, 0, 1, 0, 0.01, 0, 1};
  scene->show_from(0, state_of(constant_image(50, 50, 1.0f), h));
  const Truth t = truth_of(*scene);
  int on = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (t.dolp.at(x, y) > 0.5f) {
        ++on;
        // Points of the screen map to x = u / (1 + 0.01 u) < 33.4.
        EXPECT_LT(x, 34);
      }
  EXPECT_GT(on, 500);
}

TEST(LcdScene, AStateShowsFromItsFirstFrameAndASamplerKeepsTheStateItCaptured) {
  auto scene = make_lcd();
  const auto bright = state_of(constant_image(kW, kH, 1.0f), {1, 0, 0, 0, 1, 0, 0, 0, 1}, 5);
  const auto dark = state_of(constant_image(kW, kH, 0.0f), {1, 0, 0, 0, 1, 0, 0, 0, 1}, 6);
  scene->show_from(10, bright);
  EXPECT_EQ(scene->state_at(9), nullptr);
  EXPECT_EQ(scene->state_at(10), bright);
  auto sampler = scene->frame(20); // captured now: bright
  scene->show_from(20, dark);
  EXPECT_EQ(scene->state_at(19), bright);
  EXPECT_EQ(scene->state_at(20), dark);
  std::vector<float> s0(4), dolp(4), c2(4), s2(4);
  sampler->sample_row(3, 0, 4, {s0.data(), dolp.data(), c2.data(), s2.data()});
  EXPECT_NEAR(s0[0], 0.8 + 0.05, 1e-6) << "the sampler made before the change shows what it captured";
  const Truth t = truth_of(*scene, 20);
  EXPECT_NEAR(t.s0.at(0, 3), 0.8 * 0.02 + 0.05, 1e-6);
  // A later change supersedes one at or after its index.
  scene->show_from(15, nullptr);
  EXPECT_EQ(scene->state_at(14), bright);
  EXPECT_EQ(scene->state_at(30), nullptr);
}

} // namespace
} // namespace polar::scene
