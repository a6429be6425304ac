// "texture": demosaicing's hard case. S0 is a dead-leaves texture (sharp edges at all
// scales, fine stripes near the Nyquist limit) modulated by multi-octave value noise.
// Polarization lives on a separate layout of Voronoi regions, so polarization edges do
// not coincide with intensity edges: constant regions (one of them unpolarized),
// linear AoLP ramps (with wraps inside the region) and vortices (AoLP = +-azimuth
// around a point). Each region's AoLP rotates with the frame at its own rate.
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/image.h"
#include "scene/builtin_scenes.h"
#include "scene/dead_leaves.h"
#include "scene/fast_math.h"
#include "scene/seeded_random.h"
#include "scene/value_noise.h"

namespace polar::scene {
namespace {

constexpr float kPi = 3.14159265358979f;
constexpr std::uint64_t kRotationPeriod = 720; // frames for a half turn at rate 1
constexpr float kMaxDolp = 0.6f;               // with S0 <= 1.2 keeps I_theta <= 0.96
constexpr float kRampDolpSwing = 0.25f;

enum class RegionKind { Constant, Ramp, Vortex };

struct Region {
  RegionKind kind;
  float site_x, site_y; // Voronoi site, sensor pixels
  float aolp;           // Constant: the AoLP; Ramp: AoLP at the site; Vortex: offset
  float dolp;           // Constant: the DoLP; Ramp/Vortex: base DoLP
  float dir_x, dir_y;   // Ramp: unit direction of the AoLP gradient (sensor pixels, y down)
  float gradient;       // Ramp: radians per pixel; Vortex: +1 or -1 (winding)
  float dolp_slope;     // Ramp: DoLP change per pixel across dir
  float extent;         // typical cell radius, pixels
  int rate;             // half turns per kRotationPeriod frames (may be negative)
};

// Pixels [x_begin, next run's x_begin) of a row belong to `region`.
struct Run {
  int x_begin;
  int region;
};

class TextureScene;

class TextureFrame final : public FrameSampler {
public:
  TextureFrame(const TextureScene &scene, std::uint64_t frame);
  void sample_row(int y, int x0, int n, const StokesRow &out) const override;

private:
  struct RegionState {
    float aolp;        // this frame's AoLP / offset
    float cos2, sin2;  // of 2 * aolp
  };
  void fill_segment(const Region &r, const RegionState &st, int y, int xa, int xb, const StokesRow &out,
                    int offset) const;
  const TextureScene &scene_;
  std::vector<RegionState> states_;
};

class TextureScene final : public Scene {
public:
  explicit TextureScene(const SceneConfig &config) : Scene(config) {
    const int w = sensor_width();
    const int h = sensor_height();
    paint_s0(w, h);
    layout_regions(w, h);
  }

  std::unique_ptr<FrameSampler> frame(std::uint64_t index) const override {
    return std::make_unique<TextureFrame>(*this, index);
  }

  const ImageF &s0() const { return s0_; }
  const std::vector<Region> &regions() const { return regions_; }
  // Runs of row y, in order of x_begin; the first starts at 0.
  const Run *runs_begin(int y) const { return runs_.data() + row_start_[std::size_t(y)]; }
  const Run *runs_end(int y) const { return runs_.data() + row_start_[std::size_t(y) + 1]; }

private:
  void paint_s0(int w, int h) {
    s0_.resize(w, h);
    paint_dead_leaves(hash_words(seed(), 1), DeadLeavesParams{}, s0_);
    const ValueNoise noise(hash_words(seed(), 2), 192.0f, 6);
    std::vector<float> row(static_cast<std::size_t>(w));
    for (int y = 0; y < h; ++y) {
      noise.fill_row(y, 0, w, row.data());
      float *s = s0_.row(y);
      for (int x = 0; x < w; ++x) {
        const float albedo = std::clamp(s[x] * (0.7f + 0.6f * row[std::size_t(x)]), 0.0f, 1.0f);
        s[x] = 0.1f + 1.1f * albedo;
      }
    }
  }

  void layout_regions(int w, int h) {
    SeededRandom rng(seed(), 3);
    // Jittered grid: cells of similar size, a few hundred pixels across on the full sensor.
    const int gx = 4, gy = 3;
    const float cw = float(w) / gx, ch = float(h) / gy;
    const float extent = 0.5f * std::min(cw, ch);
    std::vector<RegionKind> kinds;
    for (int i = 0; i < gx * gy; ++i)
      kinds.push_back(i < 5 ? RegionKind::Constant : i < 9 ? RegionKind::Ramp : RegionKind::Vortex);
    for (std::size_t i = kinds.size(); i > 1; --i) // seeded shuffle
      std::swap(kinds[i - 1], kinds[std::size_t(rng.below(int(i)))]);
    bool have_unpolarized = false;
    for (int j = 0; j < gy; ++j)
      for (int i = 0; i < gx; ++i) {
        Region r{};
        r.kind = kinds[std::size_t(j * gx + i)];
        r.site_x = (float(i) + rng.uniform(0.2f, 0.8f)) * cw;
        r.site_y = (float(j) + rng.uniform(0.2f, 0.8f)) * ch;
        r.aolp = rng.uniform(-0.5f * kPi, 0.5f * kPi);
        r.extent = extent;
        const int rates[] = {-2, -1, 1, 2, 3};
        r.rate = rates[rng.below(5)];
        const float dir = rng.uniform(0.0f, 2.0f * kPi);
        r.dir_x = std::cos(dir);
        r.dir_y = std::sin(dir);
        switch (r.kind) {
        case RegionKind::Constant:
          r.dolp = have_unpolarized ? rng.uniform(0.05f, kMaxDolp) : 0.0f;
          have_unpolarized = true;
          break;
        case RegionKind::Ramp:
          r.dolp = rng.uniform(0.27f, kMaxDolp - kRampDolpSwing); // stays in [0.02, 0.6]
          r.gradient = rng.uniform(0.8f, 1.6f) * kPi / (2.0f * extent); // about a half turn across the cell
          break;
        case RegionKind::Vortex:
          r.dolp = 0.0f; // unused: DoLP depends on the distance from the core
          r.gradient = rng.below(2) ? 1.0f : -1.0f;
          break;
        }
        regions_.push_back(r);
      }

    // Nearest site per pixel (ties to the lower index), stored as runs per row.
    row_start_.assign(std::size_t(h) + 1, 0);
    std::vector<float> best(static_cast<std::size_t>(w));
    std::vector<int> label(static_cast<std::size_t>(w));
    for (int y = 0; y < h; ++y) {
      const float py = float(y) + 0.5f;
      std::fill(best.begin(), best.end(), 1e30f);
      for (std::size_t k = 0; k < regions_.size(); ++k) {
        const float sx = regions_[k].site_x;
        const float dy2 = (py - regions_[k].site_y) * (py - regions_[k].site_y);
        for (int x = 0; x < w; ++x) {
          const float dx = float(x) + 0.5f - sx;
          const float d = dx * dx + dy2;
          const bool nearer = d < best[std::size_t(x)];
          best[std::size_t(x)] = nearer ? d : best[std::size_t(x)];
          label[std::size_t(x)] = nearer ? int(k) : label[std::size_t(x)];
        }
      }
      row_start_[std::size_t(y)] = runs_.size();
      for (int x = 0; x < w; ++x)
        if (x == 0 || label[std::size_t(x)] != label[std::size_t(x) - 1])
          runs_.push_back(Run{x, label[std::size_t(x)]});
    }
    row_start_[std::size_t(h)] = runs_.size();

    // Ramp DoLP slopes: the largest distance across the ramp direction inside the cell
    // takes the full swing.
    std::vector<float> max_across(regions_.size(), 1.0f);
    for (int y = 0; y < h; ++y)
      for (const Run *run = runs_begin(y); run != runs_end(y); ++run) {
        const Region &r = regions_[std::size_t(run->region)];
        const int end = run + 1 != runs_end(y) ? run[1].x_begin : w;
        const float dy = float(y) + 0.5f - r.site_y;
        for (int x : {run->x_begin, end - 1}) { // linear in x: extremes at the run's ends
          const float across = std::fabs(dy * r.dir_x - (float(x) + 0.5f - r.site_x) * r.dir_y);
          max_across[std::size_t(run->region)] = std::max(max_across[std::size_t(run->region)], across);
        }
      }
    for (std::size_t k = 0; k < regions_.size(); ++k)
      regions_[k].dolp_slope = kRampDolpSwing / max_across[k];
  }

  ImageF s0_;
  std::vector<Region> regions_;
  std::vector<Run> runs_;
  std::vector<std::size_t> row_start_;
};

TextureFrame::TextureFrame(const TextureScene &scene, std::uint64_t frame) : scene_(scene) {
  for (const Region &r : scene.regions()) {
    // rate half turns per period: phase/2 * rate, computed exactly modulo the period.
    const std::uint64_t period = kRotationPeriod;
    const std::uint64_t step = (frame % period) * std::uint64_t(r.rate + 4 * int(period)) % period;
    const float rotation = float(0.5 * periodic_phase(step, period));
    RegionState st{};
    st.aolp = r.aolp + rotation;
    st.cos2 = float(std::cos(2.0 * double(st.aolp)));
    st.sin2 = float(std::sin(2.0 * double(st.aolp)));
    states_.push_back(st);
  }
}

void TextureFrame::fill_segment(const Region &r, const RegionState &st, int y, int xa, int xb,
                                const StokesRow &out, int offset) const {
  const float py = float(y) + 0.5f;
  const float dy = py - r.site_y;
  float *dolp = out.dolp + offset;
  float *c2 = out.cos2a + offset;
  float *s2 = out.sin2a + offset;
  const int n = xb - xa;
  switch (r.kind) {
  case RegionKind::Constant:
    for (int i = 0; i < n; ++i) {
      dolp[i] = r.dolp;
      c2[i] = st.cos2;
      s2[i] = st.sin2;
    }
    break;
  case RegionKind::Ramp: {
    // AoLP grows along dir; DoLP varies linearly across it, scaled so that it stays in
    // dolp +- kRampDolpSwing over the whole cell.
    for (int i = 0; i < n; ++i) {
      const float dx = float(xa + i) + 0.5f - r.site_x;
      const float along = dx * r.dir_x + dy * r.dir_y;
      const float across = dy * r.dir_x - dx * r.dir_y;
      fast::cos_sin_double_angle(st.aolp + r.gradient * along, c2[i], s2[i]);
      dolp[i] = r.dolp + r.dolp_slope * across;
    }
    break;
  }
  case RegionKind::Vortex: {
    // AoLP = winding * azimuth + offset (azimuth counter-clockwise as displayed, so
    // image up is +y). DoLP is 0 in the core (where the azimuth is undefined) and rises
    // smoothly towards kMaxDolp. Branch-free so that it vectorises.
    const float up = -dy;
    const float core2 = 0.25f * r.extent * r.extent;
    for (int i = 0; i < n; ++i) {
      const float dx = float(xa + i) + 0.5f - r.site_x;
      const float rr = dx * dx + up * up;
      const float inv = 1.0f / (rr + 1e-30f);
      const float c = (dx * dx - up * up) * inv;
      const float s = r.gradient * 2.0f * dx * up * inv;
      c2[i] = c * st.cos2 - s * st.sin2;
      s2[i] = s * st.cos2 + c * st.sin2;
      dolp[i] = kMaxDolp * rr / (rr + core2);
    }
    break;
  }
  }
}

void TextureFrame::sample_row(int y, int x0, int n, const StokesRow &out) const {
  std::copy_n(scene_.s0().row(y) + x0, n, out.s0);
  const int x_end = x0 + n;
  const Run *end = scene_.runs_end(y);
  for (const Run *run = scene_.runs_begin(y); run != end; ++run) {
    const int run_end = run + 1 != end ? run[1].x_begin : scene_.sensor_width();
    const int xa = std::max(run->x_begin, x0);
    const int xb = std::min(run_end, x_end);
    if (xa < xb)
      fill_segment(scene_.regions()[std::size_t(run->region)], states_[std::size_t(run->region)], y, xa, xb, out,
                   xa - x0);
  }
}

} // namespace

std::unique_ptr<Scene> make_texture_scene(const SceneConfig &config) {
  return std::make_unique<TextureScene>(config);
}

} // namespace polar::scene
