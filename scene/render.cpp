#include "scene/render.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "scene/counter_rng.h"
#include "scene/fast_math.h"

namespace polar::scene {
namespace {

// For each delivered column, the weights of cos 2a and sin 2a in cos(2 (a - theta)) for
// the filter theta over it, for even and odd delivered rows: (1,0) at 0 degrees, (0,1) at
// 45, (-1,0) at 90, (0,-1) at 135. Precomputed so the pixel loop is branch-free.
struct FilterWeights {
  std::vector<float> cos_weight[2];
  std::vector<float> sin_weight[2];

  // With polariser offsets, filter k (axis k * 45 degrees) gets the weights of its actual
  // axis, (cos, sin) of 2 (theta_k + offset_k); a zero offset keeps the exact 0/1 values.
  FilterWeights(MosaicPhase phase, int width, const std::array<float, 4> &offsets_deg = {}) {
    float exact_c[4] = {1.0f, 0.0f, -1.0f, 0.0f}, exact_s[4] = {0.0f, 1.0f, 0.0f, -1.0f};
    for (int k = 0; k < 4; ++k)
      if (offsets_deg[std::size_t(k)] != 0.0f) {
        const double axis = (45.0 * k + double(offsets_deg[std::size_t(k)])) * 3.141592653589793 / 180.0;
        exact_c[k] = float(std::cos(2.0 * axis));
        exact_s[k] = float(std::sin(2.0 * axis));
      }
    for (int ry = 0; ry < 2; ++ry) {
      cos_weight[ry].resize(std::size_t(width));
      sin_weight[ry].resize(std::size_t(width));
      for (int x = 0; x < width; ++x) {
        int k = 0;
        switch (phase.filter_at(x, ry)) {
        case FilterAngle::Deg0: k = 0; break;
        case FilterAngle::Deg45: k = 1; break;
        case FilterAngle::Deg90: k = 2; break;
        case FilterAngle::Deg135: k = 3; break;
        }
        cos_weight[ry][std::size_t(x)] = exact_c[k];
        sin_weight[ry][std::size_t(x)] = exact_s[k];
      }
    }
  }
};

// Scratch for one row in delivered order.
struct RowBuffers {
  std::vector<float> s0, dolp, cos2a, sin2a, noise;
  explicit RowBuffers(int n)
      : s0(std::size_t(n)), dolp(std::size_t(n)), cos2a(std::size_t(n)), sin2a(std::size_t(n)),
        noise(std::size_t(n)) {}
  StokesRow stokes() { return StokesRow{s0.data(), dolp.data(), cos2a.data(), sin2a.data()}; }
};

// The noise-free exposed value of each pixel of a delivered row. Without crosstalk,
// finish_row follows at once (mosaic_row); with it, on the mixed neighbours.
void clean_row(const RowBuffers &b, const float *cos_weight, const float *sin_weight, const Exposure &exposure, int n,
               float *out) {
  const float half_scale = 0.5f * exposure.scale;
  for (int i = 0; i < n; ++i)
    out[i] = half_scale * b.s0[std::size_t(i)] *
             (1.0f + b.dolp[std::size_t(i)] * (cos_weight[i] * b.cos2a[std::size_t(i)] + sin_weight[i] * b.sin2a[std::size_t(i)]));
}

// Row y of the clean mosaic after crosstalk c: (1 - c) v + c * mean of the neighbours that
// exist in the region.
void crosstalk_row(const ImageF &clean, float c, int y, float *out) {
  const int w = clean.width(), h = clean.height();
  const float *row = clean.row(y);
  const float *up = y > 0 ? clean.row(y - 1) : nullptr;
  const float *down = y + 1 < h ? clean.row(y + 1) : nullptr;
  for (int x = 0; x < w; ++x) {
    float sum = 0.0f;
    int count = 0;
    if (x > 0) { sum += row[x - 1]; ++count; }
    if (x + 1 < w) { sum += row[x + 1]; ++count; }
    if (up) { sum += up[x]; ++count; }
    if (down) { sum += down[x]; ++count; }
    out[x] = count > 0 ? (1.0f - c) * row[x] + c * (sum / float(count)) : row[x];
  }
}

// Noise and clamping of a row of noise-free exposed values; `v` may be `out`. The noise of
// the whole row is drawn first (a loop the compiler vectorises apart from the arithmetic).
void finish_row(const float *v, std::vector<float> &noise, const Exposure &exposure, const SensorRegion &region, int y,
                std::uint64_t frame, int n, float *out) {
  if (!exposure.noise) {
    for (int i = 0; i < n; ++i)
      out[i] = std::clamp(v[i], 0.0f, 1.0f);
    return;
  }
  const NoiseModel &nm = *exposure.noise;
  const PixelNoise rng(nm.seed, frame);
  const int sy = region.sensor_y(y);
  noise.resize(std::size_t(n));
  for (int i = 0; i < n; ++i)
    noise[std::size_t(i)] = rng.normal(region.sensor_x(i), sy);
  const float f = nm.full_scale_electrons;
  const float inv_f = 1.0f / f;
  const float read2 = nm.read_noise_electrons * nm.read_noise_electrons;
  for (int i = 0; i < n; ++i) {
    const float sigma = fast::sqrt_nonnegative(std::max(v[i], 0.0f) * f + read2) * inv_f;
    out[i] = std::clamp(v[i] + sigma * noise[std::size_t(i)], 0.0f, 1.0f);
  }
}

// One delivered mosaic row from its polarization, noise included.
void mosaic_row(RowBuffers &b, const float *cos_weight, const float *sin_weight, const Exposure &exposure,
                const SensorRegion &region, int y, std::uint64_t frame, int n, float *out) {
  clean_row(b, cos_weight, sin_weight, exposure, n, out);
  finish_row(out, b.noise, exposure, region, y, frame, n, out);
}

void truth_row(const RowBuffers &b, int n, float *s0, float *aolp, float *dolp) {
  std::copy_n(b.s0.data(), n, s0);
  std::copy_n(b.dolp.data(), n, dolp);
  const float *c2 = b.cos2a.data();
  const float *s2 = b.sin2a.data();
  for (int i = 0; i < n; ++i)
    aolp[i] = fast::half_angle(s2[i], c2[i]);
}

// Runs body(y_begin, y_end) over `threads` bands of [0, height).
template <typename Body> void for_row_bands(int height, int threads, const Body &body) {
  threads = std::max(1, std::min(threads, height));
  if (threads == 1) {
    body(0, height);
    return;
  }
  std::vector<std::thread> workers;
  workers.reserve(std::size_t(threads - 1));
  auto band_start = [&](int t) { return int(std::int64_t(height) * t / threads); };
  for (int t = 1; t < threads; ++t)
    workers.emplace_back([&, t] { body(band_start(t), band_start(t + 1)); });
  body(0, band_start(1));
  for (auto &w : workers)
    w.join();
}

Status check_region(const Scene &scene, const SensorRegion &region) {
  return region.validate(scene.sensor_width(), scene.sensor_height());
}

void prepare_truth(const SensorRegion &region, std::uint64_t frame, Truth &truth) {
  truth.region = region;
  truth.frame = frame;
  truth.s0.resize(region.width, region.height);
  truth.aolp.resize(region.width, region.height);
  truth.dolp.resize(region.width, region.height);
}

// Crosstalk, noise and clamping of a whole clean mosaic into `mosaic`.
void finish_with_crosstalk(const ImageF &clean, const Exposure &exposure, const SensorRegion &region,
                           std::uint64_t frame, int threads, ImageF &mosaic) {
  const int w = clean.width();
  for_row_bands(clean.height(), threads, [&](int y_begin, int y_end) {
    std::vector<float> mixed(static_cast<std::size_t>(w)), noise;
    for (int y = y_begin; y < y_end; ++y) {
      crosstalk_row(clean, exposure.imperfections.crosstalk, y, mixed.data());
      finish_row(mixed.data(), noise, exposure, region, y, frame, w, mosaic.row(y));
    }
  });
}

} // namespace

Result<std::array<float, 4>> parse_polariser_offsets_deg(std::string_view text) {
  const std::string accepted = "'" + std::string(text.substr(0, 80)) +
                               "' is not 4 comma-separated numbers of degrees in [-45, 45] (for the 0, 45, 90 and 135 "
                               "degree filters, e.g. 0.5,-0.3,0,0.2)";
  std::array<float, 4> offsets{};
  std::size_t start = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::size_t end = k < 3 ? text.find(',', start) : text.size();
    if (end == std::string_view::npos)
      return Status::error(accepted);
    const std::string part(text.substr(start, end - start));
    char *stop = nullptr;
    const double v = part.empty() ? NAN : std::strtod(part.c_str(), &stop);
    if (part.empty() || stop != part.c_str() + part.size() || !std::isfinite(v) ||
        std::fabs(v) > double(kMaxPolariserOffsetDeg))
      return Status::error(accepted);
    offsets[k] = float(v);
    start = end + 1;
  }
  return offsets;
}

bool SensorImperfections::perfect() const {
  return crosstalk == 0.0f && polariser_offsets_deg == std::array<float, 4>{0.0f, 0.0f, 0.0f, 0.0f};
}

Status Exposure::validate() const {
  for (std::size_t k = 0; k < 4; ++k) {
    const float d = imperfections.polariser_offsets_deg[k];
    if (!std::isfinite(d) || std::fabs(d) > kMaxPolariserOffsetDeg)
      return Status::error("polariser offset of the " + std::to_string(45 * k) + " degree filter=" + std::to_string(d) +
                           " must be a finite number of degrees in [-45, 45]");
  }
  if (!std::isfinite(imperfections.crosstalk) || imperfections.crosstalk < 0.0f ||
      imperfections.crosstalk >= kMaxCrosstalk)
    return Status::error("crosstalk=" + std::to_string(imperfections.crosstalk) + " must be a number in [0, 0.5)");
  if (!std::isfinite(scale) || scale <= 0.0f)
    return Status::error("exposure scale=" + std::to_string(scale) + " must be a finite number > 0");
  if (noise) {
    if (!std::isfinite(noise->full_scale_electrons) || noise->full_scale_electrons <= 0.0f)
      return Status::error("noise full_scale_electrons=" + std::to_string(noise->full_scale_electrons) +
                           " must be a finite number > 0");
    if (!std::isfinite(noise->read_noise_electrons) || noise->read_noise_electrons < 0.0f)
      return Status::error("noise read_noise_electrons=" + std::to_string(noise->read_noise_electrons) +
                           " must be a finite number >= 0");
  }
  return {};
}

Status render_frame(const Scene &scene, std::uint64_t frame, const SensorRegion &region, const Exposure &exposure,
                    ImageF &mosaic, Truth *truth, int threads) {
  if (Status st = check_region(scene, region); !st)
    return st;
  if (Status st = exposure.validate(); !st)
    return st;
  if (threads < 1)
    return Status::error("render threads=" + std::to_string(threads) + " must be >= 1");
  const int w = region.width, h = region.height;
  mosaic.resize(w, h);
  if (truth)
    prepare_truth(region, frame, *truth);
  const std::unique_ptr<FrameSampler> sampler = scene.frame(frame);
  const FilterWeights weights(region.phase(), w, exposure.imperfections.polariser_offsets_deg);
  const bool crosstalk = exposure.imperfections.crosstalk > 0.0f;
  ImageF clean; // with crosstalk: the noise-free exposed mosaic
  if (crosstalk)
    clean.resize(w, h);

  for_row_bands(h, threads, [&](int y_begin, int y_end) {
    RowBuffers b(w);
    for (int y = y_begin; y < y_end; ++y) {
      sampler->sample_row(region.sensor_y(y), region.offset_x, w, b.stokes());
      if (region.reverse_x)
        for (auto *v : {&b.s0, &b.dolp, &b.cos2a, &b.sin2a})
          std::reverse(v->begin(), v->end());
      if (crosstalk)
        clean_row(b, weights.cos_weight[y & 1].data(), weights.sin_weight[y & 1].data(), exposure, w, clean.row(y));
      else
        mosaic_row(b, weights.cos_weight[y & 1].data(), weights.sin_weight[y & 1].data(), exposure, region, y,
                   frame, w, mosaic.row(y));
      if (truth)
        truth_row(b, w, truth->s0.row(y), truth->aolp.row(y), truth->dolp.row(y));
    }
  });
  if (crosstalk)
    finish_with_crosstalk(clean, exposure, region, frame, threads, mosaic);
  return {};
}

Status render_truth(const Scene &scene, std::uint64_t frame, const SensorRegion &region, Truth &out) {
  if (Status st = check_region(scene, region); !st)
    return st;
  prepare_truth(region, frame, out);
  const std::unique_ptr<FrameSampler> sampler = scene.frame(frame);
  RowBuffers b(region.width);
  for (int y = 0; y < region.height; ++y) {
    sampler->sample_row(region.sensor_y(y), region.offset_x, region.width, b.stokes());
    if (region.reverse_x)
      for (auto *v : {&b.s0, &b.dolp, &b.cos2a, &b.sin2a})
        std::reverse(v->begin(), v->end());
    truth_row(b, region.width, out.s0.row(y), out.aolp.row(y), out.dolp.row(y));
  }
  return {};
}

Status render_mosaic(const Truth &truth, MosaicPhase phase, const Exposure &exposure, ImageF &mosaic) {
  const int w = truth.s0.width(), h = truth.s0.height();
  if (truth.aolp.width() != w || truth.aolp.height() != h || truth.dolp.width() != w || truth.dolp.height() != h)
    return Status::error("truth planes differ in size: s0 " + std::to_string(w) + "x" + std::to_string(h) +
                         ", aolp " + std::to_string(truth.aolp.width()) + "x" + std::to_string(truth.aolp.height()) +
                         ", dolp " + std::to_string(truth.dolp.width()) + "x" + std::to_string(truth.dolp.height()));
  if (truth.region.width != w || truth.region.height != h)
    return Status::error("truth planes are " + std::to_string(w) + "x" + std::to_string(h) +
                         " but truth.region is " + truth.region.describe() + " (sizes must match)");
  if (Status st = exposure.validate(); !st)
    return st;
  mosaic.resize(w, h);
  const FilterWeights weights(phase, w, exposure.imperfections.polariser_offsets_deg);
  const bool crosstalk = exposure.imperfections.crosstalk > 0.0f;
  ImageF clean;
  if (crosstalk)
    clean.resize(w, h);
  RowBuffers b(w);
  for (int y = 0; y < h; ++y) {
    std::copy_n(truth.s0.row(y), w, b.s0.data());
    std::copy_n(truth.dolp.row(y), w, b.dolp.data());
    const float *aolp = truth.aolp.row(y);
    // AoLP is in [-pi/2, pi/2), so no range reduction is needed (and any input is safe).
    for (int i = 0; i < w; ++i) {
      float s, c;
      fast::sincos_half_turn(aolp[i], s, c);
      b.cos2a[std::size_t(i)] = c * c - s * s;
      b.sin2a[std::size_t(i)] = 2.0f * s * c;
    }
    if (crosstalk)
      clean_row(b, weights.cos_weight[y & 1].data(), weights.sin_weight[y & 1].data(), exposure, w, clean.row(y));
    else
      mosaic_row(b, weights.cos_weight[y & 1].data(), weights.sin_weight[y & 1].data(), exposure, truth.region, y,
                 truth.frame, w, mosaic.row(y));
  }
  if (crosstalk)
    finish_with_crosstalk(clean, exposure, truth.region, truth.frame, 1, mosaic);
  return {};
}

Status render_mosaic(const Truth &truth, const Exposure &exposure, ImageF &mosaic) {
  return render_mosaic(truth, truth.region.phase(), exposure, mosaic);
}

} // namespace polar::scene
