// "spheres": three spheres and a cylinder of a plastic with n = 1.5 in front of a wall
// and a tiled floor, lit from the upper left. Their polarization follows the Fresnel
// equations: two spheres and the cylinder are diffuse (AoLP = azimuth of the surface
// normal, DoLP from the zenith angle), one sphere is glossy (specular: AoLP = azimuth +
// 90 degrees, DoLP up to 1 at Brewster's angle). The objects drift along closed paths and
// spin (their checker textures turn), the cylinder also turns in the image plane. Wall
// and floor carry polarization unlike any object's, so every occlusion edge is sharp in
// S0, AoLP and DoLP at once.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/image.h"
#include "scene/builtin_scenes.h"
#include "scene/fresnel.h"
#include "scene/seeded_random.h"
#include "scene/value_noise.h"

namespace polar::scene {
namespace {

// Light direction in view coordinates (x right, y up, z towards the camera), normalised.
constexpr float kLightX = -0.42f, kLightY = 0.52f, kLightZ = 0.7437f;
constexpr float kAmbient = 0.2f;

// Wall above the horizon, floor below: (AoLP, DoLP). The floor polarizes horizontally
// (AoLP 0) and more strongly towards the horizon, where light grazes it.
constexpr float kWallAolp = 1.0471976f; // 60 degrees
constexpr float kWallDolp = 0.08f;
constexpr float kFloorAolp = 0.0f;
constexpr float kFloorDolpNear = 0.1f, kFloorDolpHorizon = 0.35f;
constexpr float kBackgroundGain = 1.2f; // S0 = gain * albedo, albedo <= 1

enum class Finish { Diffuse, Glossy };

struct SphereSpec {
  float base_x, base_y; // centre, in units of the sensor size
  float radius;         // in units of min(width, height)
  Finish finish;
  float bright, dark;   // checker albedos
  float gain;           // S0 = gain * albedo * shading
};

// Painter's order, back to front (the glossy sphere is in front).
constexpr std::array<SphereSpec, 3> kSpheres = {{
    {0.62f, 0.40f, 0.12f, Finish::Diffuse, 0.80f, 0.40f, 1.45f},
    {0.30f, 0.52f, 0.17f, Finish::Diffuse, 0.78f, 0.42f, 1.45f},
    {0.80f, 0.68f, 0.10f, Finish::Glossy, 0.90f, 0.62f, 1.05f},
}};

// Per sphere per frame.
struct SpherePose {
  float cx, cy, r, inv_r; // pixels
  float rot[9];           // texture rotation (row-major), applied to the view-space normal
  Finish finish;
  float bright, dark, gain;
};

struct CylinderPose {
  float cx, cy;          // centre, pixels
  float half_length;     // along the axis
  float radius;
  float ax, ay;          // unit axis, sensor coordinates (y down)
  float px, py;          // unit across-axis direction, sensor coordinates
  float cos2, sin2;      // diffuse AoLP (azimuth of the across direction), doubled angle
  float spin_c, spin_s;  // spin about the axis (turns the stripes)
  float light_across;    // L . across-direction (in view coordinates)
};

// Closed-path motion of each object, fixed by the seed.
struct Motion {
  float jitter_x, jitter_y;      // offset of the path centre, units of min(w, h)
  float amp_x, amp_y;            // path radii, units of min(w, h)
  float phase0;                  // radians
  std::uint64_t period;          // frames per loop
  float axis_x, axis_y, axis_z;  // spin axis (unit)
  std::uint64_t spin_period;     // frames per turn
};

Motion random_motion(SeededRandom &rng) {
  Motion m{};
  m.jitter_x = rng.uniform(-0.05f, 0.05f);
  m.jitter_y = rng.uniform(-0.04f, 0.04f);
  m.amp_x = rng.uniform(0.03f, 0.08f);
  m.amp_y = rng.uniform(0.02f, 0.05f);
  m.phase0 = rng.uniform(0.0f, 6.2831853f);
  m.period = 200 + std::uint64_t(rng.below(400));
  const float z = rng.uniform(-1.0f, 1.0f);
  const float az = rng.uniform(0.0f, 6.2831853f);
  const float s = std::sqrt(1.0f - z * z);
  m.axis_x = s * std::cos(az);
  m.axis_y = s * std::sin(az);
  m.axis_z = z;
  m.spin_period = 120 + std::uint64_t(rng.below(360));
  return m;
}

// Rotation by `angle` about unit axis (x, y, z) (Rodrigues), row-major.
void axis_rotation(float x, float y, float z, double angle, float *m) {
  const float c = float(std::cos(angle)), s = float(std::sin(angle)), t = 1.0f - c;
  const float r[9] = {t * x * x + c,     t * x * y - s * z, t * x * z + s * y,
                      t * x * y + s * z, t * y * y + c,     t * y * z - s * x,
                      t * x * z - s * y, t * y * z + s * x, t * z * z + c};
  std::copy(r, r + 9, m);
}

// Checker parity of a point on the unit sphere, `cells` cells per unit; q in [-1, 1].
inline int checker3(float qx, float qy, float qz, float cells) {
  // Shifted to positive values so that truncation is floor (no floor() call).
  const int ix = int((qx + 2.0f) * cells), iy = int((qy + 2.0f) * cells), iz = int((qz + 2.0f) * cells);
  return (ix + iy + iz) & 1;
}

class SpheresScene;

class SpheresFrame final : public FrameSampler {
public:
  SpheresFrame(const SpheresScene &scene, std::uint64_t frame);
  void sample_row(int y, int x0, int n, const StokesRow &out) const override;

private:
  void draw_sphere(const SpherePose &s, int y, int x0, int n, const StokesRow &out) const;
  void draw_cylinder(int y, int x0, int n, const StokesRow &out) const;

  const SpheresScene &scene_;
  std::array<SpherePose, kSpheres.size()> spheres_{};
  CylinderPose cyl_{};
};

class SpheresScene final : public Scene {
public:
  explicit SpheresScene(const SceneConfig &config) : Scene(config) {
    SeededRandom rng(seed(), 10);
    for (auto &m : motions_)
      m = random_motion(rng);
    cylinder_motion_ = random_motion(rng);
    cylinder_turn_period_ = 300 + std::uint64_t(rng.below(600));
    cylinder_angle0_ = rng.uniform(0.0f, 3.1415927f);
    paint_background();
  }

  std::unique_ptr<FrameSampler> frame(std::uint64_t index) const override {
    return std::make_unique<SpheresFrame>(*this, index);
  }

  float horizon_y() const { return 0.58f * float(sensor_height()); }
  const ImageF &albedo() const { return albedo_; }
  const Motion &sphere_motion(std::size_t i) const { return motions_[i]; }
  const Motion &cylinder_motion() const { return cylinder_motion_; }
  std::uint64_t cylinder_turn_period() const { return cylinder_turn_period_; }
  float cylinder_angle0() const { return cylinder_angle0_; }

private:
  // Wall: value noise with thin dark panel joints; floor: checker tiles with noise.
  void paint_background() {
    const int w = sensor_width(), h = sensor_height();
    const float unit = float(std::min(w, h));
    albedo_.resize(w, h);
    const ValueNoise wall_noise(hash_words(seed(), 11), 160.0f, 6);
    const ValueNoise floor_noise(hash_words(seed(), 12), 64.0f, 4);
    const float panel = 0.11f * unit, joint = std::max(1.0f, 0.004f * unit);
    const float tile = 0.09f * unit;
    const float horizon = horizon_y();
    std::vector<float> noise(static_cast<std::size_t>(w));
    for (int y = 0; y < h; ++y) {
      float *row = albedo_.row(y);
      const float py = float(y) + 0.5f;
      if (py < horizon) {
        wall_noise.fill_row(y, 0, w, noise.data());
        for (int x = 0; x < w; ++x) {
          const float px = float(x) + 0.5f;
          const bool in_joint = std::fmod(px, panel) < joint;
          row[x] = in_joint ? 0.12f : 0.3f + 0.5f * noise[std::size_t(x)];
        }
      } else {
        floor_noise.fill_row(y, 0, w, noise.data());
        const int ty = int((py - horizon) / tile);
        for (int x = 0; x < w; ++x) {
          const int tx = int((float(x) + 0.5f) / tile);
          const float base = ((tx + ty) & 1) ? 0.62f : 0.28f;
          row[x] = base * (0.8f + 0.4f * noise[std::size_t(x)]);
        }
      }
    }
  }

  std::array<Motion, kSpheres.size()> motions_{};
  Motion cylinder_motion_{};
  std::uint64_t cylinder_turn_period_ = 1;
  float cylinder_angle0_ = 0.0f;
  ImageF albedo_;
};

SpheresFrame::SpheresFrame(const SpheresScene &scene, std::uint64_t frame) : scene_(scene) {
  const float w = float(scene.sensor_width()), h = float(scene.sensor_height());
  const float unit = std::min(w, h);
  for (std::size_t i = 0; i < kSpheres.size(); ++i) {
    const SphereSpec &spec = kSpheres[i];
    const Motion &m = scene.sphere_motion(i);
    const double t = periodic_phase(frame, m.period) + m.phase0;
    SpherePose &p = spheres_[i];
    p.cx = spec.base_x * w + (m.jitter_x + m.amp_x * float(std::cos(t))) * unit;
    p.cy = spec.base_y * h + (m.jitter_y + m.amp_y * float(std::sin(t))) * unit;
    p.r = spec.radius * unit;
    p.inv_r = 1.0f / p.r;
    axis_rotation(m.axis_x, m.axis_y, m.axis_z, periodic_phase(frame, m.spin_period), p.rot);
    p.finish = spec.finish;
    p.bright = spec.bright;
    p.dark = spec.dark;
    p.gain = spec.gain;
  }

  const Motion &m = scene.cylinder_motion();
  const double t = periodic_phase(frame, m.period) + m.phase0;
  cyl_.cx = 0.50f * w + (m.jitter_x + m.amp_x * float(std::cos(t))) * unit;
  cyl_.cy = 0.72f * h + (m.jitter_y + m.amp_y * float(std::sin(t))) * unit;
  cyl_.half_length = 0.28f * unit;
  cyl_.radius = 0.055f * unit;
  const double angle = scene.cylinder_angle0() + periodic_phase(frame, scene.cylinder_turn_period());
  cyl_.ax = float(std::cos(angle));
  cyl_.ay = float(std::sin(angle));
  cyl_.px = -cyl_.ay;
  cyl_.py = cyl_.ax;
  // Azimuth of the across direction in display orientation (y up): atan2(-py, px).
  const double across_azimuth = std::atan2(-double(cyl_.py), double(cyl_.px));
  cyl_.cos2 = float(std::cos(2.0 * across_azimuth));
  cyl_.sin2 = float(std::sin(2.0 * across_azimuth));
  const double spin = periodic_phase(frame, m.spin_period);
  cyl_.spin_c = float(std::cos(spin));
  cyl_.spin_s = float(std::sin(spin));
  cyl_.light_across = kLightX * cyl_.px - kLightY * cyl_.py;
}

void SpheresFrame::sample_row(int y, int x0, int n, const StokesRow &out) const {
  const float py = float(y) + 0.5f;
  const float horizon = scene_.horizon_y();
  float aolp, dolp;
  if (py < horizon) {
    aolp = kWallAolp;
    dolp = kWallDolp;
  } else {
    const float depth = std::min(1.0f, (py - horizon) / (float(scene_.sensor_height()) - horizon));
    aolp = kFloorAolp;
    dolp = kFloorDolpHorizon + (kFloorDolpNear - kFloorDolpHorizon) * depth;
  }
  const float c2 = std::cos(2.0f * aolp), s2 = std::sin(2.0f * aolp);
  const float *albedo = scene_.albedo().row(y) + x0;
  for (int i = 0; i < n; ++i) {
    out.s0[i] = kBackgroundGain * albedo[i];
    out.dolp[i] = dolp;
    out.cos2a[i] = c2;
    out.sin2a[i] = s2;
  }
  // Painter's order: the cylinder stands between the two back spheres and the glossy one.
  draw_sphere(spheres_[0], y, x0, n, out);
  draw_sphere(spheres_[1], y, x0, n, out);
  draw_cylinder(y, x0, n, out);
  draw_sphere(spheres_[2], y, x0, n, out);
}

void SpheresFrame::draw_sphere(const SpherePose &s, int y, int x0, int n, const StokesRow &out) const {
  const float dyd = (float(y) + 0.5f - s.cy) * s.inv_r; // downwards, units of r
  if (dyd <= -1.0f || dyd >= 1.0f)
    return;
  const float half = s.r * std::sqrt(1.0f - dyd * dyd);
  const int xa = std::max(x0, int(std::floor(s.cx - half - 0.5f)));
  const int xb = std::min(x0 + n, int(std::ceil(s.cx + half - 0.5f)) + 1);
  const float up = -dyd;
  for (int x = xa; x < xb; ++x) {
    const float dx = (float(x) + 0.5f - s.cx) * s.inv_r;
    const float sin2 = dx * dx + up * up; // sin^2 of the zenith angle
    if (sin2 >= 1.0f)
      continue;
    const float nz = std::sqrt(1.0f - sin2); // normal (dx, up, nz), view coordinates
    const float lambert = std::max(0.0f, dx * kLightX + up * kLightY + nz * kLightZ);
    const float shade = kAmbient + (1.0f - kAmbient) * lambert;
    const float qx = s.rot[0] * dx + s.rot[1] * up + s.rot[2] * nz;
    const float qy = s.rot[3] * dx + s.rot[4] * up + s.rot[5] * nz;
    const float qz = s.rot[6] * dx + s.rot[7] * up + s.rot[8] * nz;
    const float albedo = checker3(qx, qy, qz, 2.0f) ? s.bright : s.dark;
    // Normal azimuth phi = atan2(up, dx): cos 2phi and sin 2phi without trigonometry.
    const bool centre = sin2 < 1e-12f;
    const float inv = centre ? 0.0f : 1.0f / sin2;
    float c2 = centre ? 1.0f : (dx * dx - up * up) * inv;
    float s2 = 2.0f * dx * up * inv;
    float dolp;
    if (s.finish == Finish::Diffuse) {
      dolp = diffuse_dolp(sin2, nz);
    } else {
      dolp = specular_dolp(sin2, nz);
      c2 = -c2; // polarized perpendicular to the plane of incidence: azimuth + 90 degrees
      s2 = -s2;
    }
    const int i = x - x0;
    out.s0[i] = s.gain * albedo * shade;
    out.dolp[i] = dolp;
    out.cos2a[i] = c2;
    out.sin2a[i] = s2;
  }
}

void SpheresFrame::draw_cylinder(int y, int x0, int n, const StokesRow &out) const {
  const CylinderPose &c = cyl_;
  const float dy = float(y) + 0.5f - c.cy;
  // Pixel centres with |d . axis| < half_length and |d . across| < radius form one
  // interval of x on this row; find it, then test each pixel exactly.
  float lo = -1e30f, hi = 1e30f;
  auto clip = [&](float kx, float ky, float limit) {
    const float rest = ky * dy;
    if (std::fabs(kx) < 1e-9f) {
      if (std::fabs(rest) >= limit)
        hi = lo - 1.0f; // empty
      return;
    }
    float a = (-limit - rest) / kx, b = (limit - rest) / kx;
    if (a > b)
      std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
  };
  clip(c.ax, c.ay, c.half_length);
  clip(c.px, c.py, c.radius);
  if (!(lo < hi))
    return;
  const int xa = std::max(x0, int(std::floor(c.cx + lo - 0.5f)));
  const int xb = std::min(x0 + n, int(std::ceil(c.cx + hi - 0.5f)) + 1);
  const float inv_radius = 1.0f / c.radius;
  const float inv_half = 1.0f / c.half_length;
  for (int x = xa; x < xb; ++x) {
    const float dx = float(x) + 0.5f - c.cx;
    const float along = dx * c.ax + dy * c.ay;
    const float v = (dx * c.px + dy * c.py) * inv_radius; // -1 .. 1 across
    if (std::fabs(along) >= c.half_length || std::fabs(v) >= 1.0f)
      continue;
    const float sin2 = v * v;
    const float nz = std::sqrt(1.0f - sin2);
    const float lambert = std::max(0.0f, v * c.light_across + nz * kLightZ);
    const float shade = kAmbient + (1.0f - kAmbient) * lambert;
    // Stripes around the circumference turn with the spin; bands along the axis.
    const float around = v * c.spin_c + nz * c.spin_s;
    const int stripe = int((around + 2.0f) * 3.0f);
    const int band = int((along * inv_half + 2.0f) * 3.0f);
    const float albedo = ((stripe + band) & 1) ? 0.75f : 0.38f;
    const int i = x - x0;
    out.s0[i] = 1.45f * albedo * shade;
    out.dolp[i] = diffuse_dolp(sin2, nz);
    out.cos2a[i] = c.cos2;
    out.sin2a[i] = c.sin2;
  }
}

} // namespace

std::unique_ptr<Scene> make_spheres_scene(const SceneConfig &config) {
  return std::make_unique<SpheresScene>(config);
}

} // namespace polar::scene
