// Times the classical demosaicers on a full IMX250MZR frame (2448x2048) and the
// Stokes -> AoLP/DoLP kernel of every kernel tier this CPU runs, side by side.
//
//   polar-demosaic-bench [--runs N] [--width W --height H]
//
// POLAR_KERNEL_TIER=generic|avx2 lowers the tier the demosaicers use.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/stokes.h"
#include "demosaic/demosaicer.h"
#include "kernels/kernel_set.h"
#include "kernels/polar_math.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Timing {
  double median_ms = 0;
  double min_ms = 0;
};

Timing time_runs(int runs, const std::function<void()> &work) {
  work(); // warm-up: first-touch of outputs, buffer growth
  std::vector<double> ms;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    work();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms.front()};
}

// A smooth random polarization field (a few low-frequency waves per quantity) rendered
// through the sensor's filters in the sensor's own phase.
polar::ImageF smooth_mosaic(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  struct Wave {
    float fx, fy, phase;
  };
  auto waves = [&] {
    std::vector<Wave> w(3);
    for (auto &v : w)
      v = {u(rng) * 0.02f, u(rng) * 0.02f, u(rng) * 6.2831853f};
    return w;
  };
  const auto ws0 = waves(), waolp = waves(), wdolp = waves();
  auto field = [](const std::vector<Wave> &w, float x, float y) {
    float s = 0;
    for (const auto &v : w)
      s += std::sin(v.fx * x + v.fy * y + v.phase);
    return s / float(w.size()); // in [-1, 1]
  };
  polar::ImageF mosaic(width, height);
  const polar::MosaicPhase phase{};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float s0 = 1.0f + 0.6f * field(ws0, float(x), float(y));
      const float aolp = 1.5f * field(waolp, float(x), float(y));
      const float dolp = 0.5f + 0.4f * field(wdolp, float(x), float(y));
      const polar::Stokes s = polar::stokes_from_polarization(s0, aolp, dolp);
      mosaic.at(x, y) = polar::intensity_through_filter(s, phase.filter_at(x, y));
    }
  return mosaic;
}

int parse_positive(const char *flag, const char *text) {
  char *end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (!end || *end || v <= 0 || v > 1000000) {
    std::fprintf(stderr, "%s: '%s' is not a positive integer\n", flag, text);
    std::exit(2);
  }
  return int(v);
}

} // namespace

int main(int argc, char **argv) {
  int runs = 15, width = 2448, height = 2048;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--runs") && has_value)
      runs = parse_positive("--runs", argv[++i]);
    else if (!std::strcmp(argv[i], "--width") && has_value)
      width = parse_positive("--width", argv[++i]);
    else if (!std::strcmp(argv[i], "--height") && has_value)
      height = parse_positive("--height", argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--runs N] [--width W --height H]\n", argv[0]);
      return 2;
    }
  }
  using polar::kernels::CpuTier;
  const polar::kernels::KernelSet kernels = polar::kernels::select_kernel_set();
  std::printf("frame %dx%d, %d runs per case (median, min), one thread\n", width, height, runs);
  std::printf("kernel tier: aolp/dolp %s, demosaic rows %s (detected %s)%s%s\n",
              std::string(kernels.polar_math->tier).c_str(), std::string(kernels.demosaic_rows->tier).c_str(),
              std::string(polar::kernels::tier_name(polar::kernels::detected_tier())).c_str(),
              kernels.override_note.empty() ? "" : "; ", kernels.override_note.c_str());

  const polar::ImageF mosaic = smooth_mosaic(width, height, 20240611u);
  const double mpix = double(width) * double(height) / 1e6;

  std::printf("\n%-12s %10s %10s %10s\n", "method", "median ms", "min ms", "Mpix/s");
  for (const std::string &method : polar::classical_methods()) {
    auto made = polar::make_classical_demosaicer(method, kernels);
    if (!made) {
      std::fprintf(stderr, "%s\n", made.message().c_str());
      return 1;
    }
    polar::Demosaicer &d = **made;
    polar::PolarPlanes out;
    bool failed = false;
    const Timing t = time_runs(runs, [&] { failed |= !d.demosaic(mosaic, polar::MosaicPhase{}, out).ok(); });
    if (failed) {
      std::fprintf(stderr, "%s failed on the benchmark frame\n", method.c_str());
      return 1;
    }
    std::printf("%-12s %10.2f %10.2f %10.1f\n", method.c_str(), t.median_ms, t.min_ms, mpix / (t.median_ms / 1e3));
  }

  // The kernel alone, over whole-frame arrays of the bilinear result's Stokes planes.
  polar::PolarPlanes planes;
  auto bilinear = polar::make_classical_demosaicer("bilinear", kernels);
  if (!bilinear || !(*bilinear)->demosaic(mosaic, polar::MosaicPhase{}, planes).ok())
    return 1;
  const std::size_t n = planes.s0.size();
  std::vector<const polar::kernels::PolarMathKernels *> tables = {&polar::kernels::polar_math_reference()};
  for (CpuTier tier : {CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512})
    if (const auto set = polar::kernels::kernel_set_for(tier))
      tables.push_back(set->polar_math);

  std::printf("\n%-12s %10s %10s %10s %14s\n", "aolp/dolp", "median ms", "min ms", "Mpix/s", "vs reference");
  double reference_ms = 0;
  for (const auto *k : tables) {
    const Timing t = time_runs(runs, [&] {
      k->stokes_to_aolp_dolp(planes.s0.data(), planes.s1.data(), planes.s2.data(), planes.aolp.data(),
                             planes.dolp.data(), n);
    });
    if (reference_ms == 0)
      reference_ms = t.median_ms;
    std::printf("%-12s %10.2f %10.2f %10.1f %13.2fx\n", std::string(k->tier).c_str(), t.median_ms, t.min_ms,
                mpix / (t.median_ms / 1e3), reference_ms / t.median_ms);
  }
  return 0;
}
