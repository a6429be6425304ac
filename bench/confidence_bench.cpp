// How well the AoLP sigma of demosaic/confidence_planes.h describes the real AoLP errors:
// renders the built-in scenes with sensor noise at several exposures and gains (scene/,
// with exact ground truth), demosaics them with every method, and prints per method the
// fraction of valid pixels whose true AoLP lies within +-1 and +-2 sigma (68.3% and 95.4%
// for a calibrated Gaussian) and the median error and sigma.
//
//   polar-confidence-bench [--size N] [--fit] [--seeds A..B] [--no-pfadn]
//
// --fit also searches, per method, the noise and structure gains whose sigma covers the
// errors as a Gaussian would (68.3% and 95.4%) and prints them, for the table of
// confidence_planes.cpp. The fit's seeds (default 1..3) and the check's (default 101..103,
// what the unit test uses) differ; neither is the evaluation set.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "core/polar_planes.h"
#include "core/quality_metrics.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_factory.h"
#include "demosaic/demosaicer.h"
#include "kernels/kernel_set.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace {

// One rendered capture: truth, mosaic, gain.
struct Capture {
  polar::scene::Truth truth;
  polar::ImageF mosaic;
  double gain_db = 0;
};

// Per valid pixel: the AoLP error and the inputs of the sigma model.
struct Sample {
  float error;     // |AoLP error|, radians in [0, pi/2]
  float p;         // sqrt(S1^2 + S2^2)
  float var_s;     // noise variance of S1 (or S2) at this pixel
  float structure; // |grad S0|
};

std::vector<Capture> render_captures(int size, int seed_from, int seed_to) {
  // Exposure scale and gain: bright and dim at unity gain, dim at 12 dB (a quarter of the
  // electrons per full scale at the same brightness).
  struct Setting {
    float scale;
    double gain_db;
  };
  const Setting settings[] = {{1.0f, 0.0}, {0.25f, 0.0}, {0.25f, 12.0}};
  std::vector<Capture> out;
  for (std::string_view name : polar::scene::scene_names())
    for (int seed = seed_from; seed <= seed_to; ++seed)
      for (const Setting &s : settings) {
        if (name == "lcd") // shows only ambient light until a screen state is given (scene/lcd_scene.h)
          continue;
        auto scene = polar::scene::make_scene({.name = std::string(name), .seed = std::uint64_t(seed), .sensor_width = size,
                                               .sensor_height = size});
        if (!scene) {
          std::fprintf(stderr, "%s\n", scene.message().c_str());
          std::exit(1);
        }
        polar::scene::Exposure exposure;
        exposure.scale = s.scale;
        const polar::SensorNoise sensor;
        exposure.noise = polar::scene::NoiseModel{
            .full_scale_electrons = float(sensor.full_well_electrons / std::pow(10.0, s.gain_db / 20.0)),
            .read_noise_electrons = float(sensor.read_noise_electrons),
            .seed = std::uint64_t(seed) * 7919u};
        Capture c;
        c.gain_db = s.gain_db;
        const auto region = polar::scene::SensorRegion::full(size, size);
        if (auto st = polar::scene::render_frame(**scene, 0, region, exposure, c.mosaic, &c.truth); !st) {
          std::fprintf(stderr, "%s\n", st.message().c_str());
          std::exit(1);
        }
        out.push_back(std::move(c));
      }
  return out;
}

// Demosaics every capture with `method` and collects the samples of the valid pixels.
std::vector<Sample> collect(const std::vector<Capture> &captures, const std::string &method,
                            const polar::kernels::KernelSet &kernels, bool &ok) {
  polar::DemosaicSettings settings;
  settings.method = method;
  settings.threads = 2;
  auto demosaicer = polar::make_demosaicer(settings, kernels, nullptr);
  ok = bool(demosaicer);
  std::vector<Sample> samples;
  if (!ok) {
    std::fprintf(stderr, "%s: %s\n", method.c_str(), demosaicer.message().c_str());
    return samples;
  }
  const polar::ConfidenceSettings confidence;
  for (const Capture &c : captures) {
    polar::PolarPlanes planes;
    if (auto st = (*demosaicer)->run(c.mosaic, c.truth.region.phase(), planes); !st) {
      std::fprintf(stderr, "%s: %s\n", method.c_str(), st.message().c_str());
      ok = false;
      return samples;
    }
    // Validity as polard computes it with the method's shipped calibration.
    const polar::ConfidenceInputs in{&c.mosaic, c.gain_db, 12};
    const auto terms = polar::noise_terms(confidence.sensor, c.gain_db, 12);
    if (auto st = polar::compute_confidence(in, confidence, polar::confidence_calibration(method), planes, true, false);
        !st || !terms) {
      std::fprintf(stderr, "%s\n", (st ? terms.message() : st.message()).c_str());
      ok = false;
      return samples;
    }
    const int w = planes.width(), h = planes.height();
    for (int y = 2; y < h - 2; ++y)
      for (int x = 2; x < w - 2; ++x) {
        if (planes.validity.at(x, y) != 0)
          continue;
        const float s1 = planes.s1.at(x, y), s2 = planes.s2.at(x, y);
        const float p = std::sqrt(s1 * s1 + s2 * s2);
        samples.push_back({float(polar::aolp_difference(planes.aolp.at(x, y), c.truth.aolp.at(x, y))), p,
                           polar::stokes_variance(*terms, planes.s0.at(x, y)), polar::s0_gradient(planes.s0, x, y)});
      }
  }
  return samples;
}

float sigma_of(const Sample &s, polar::ConfidenceCalibration c) {
  return polar::aolp_sigma_of(polar::polarisation_sigma(s.var_s, s.structure, c), s.p);
}

struct Coverage {
  double within1 = 0, within2 = 0, median_error = 0, median_sigma = 0;
};

Coverage coverage(const std::vector<Sample> &samples, polar::ConfidenceCalibration c) {
  Coverage r;
  std::vector<float> errors, sigmas;
  errors.reserve(samples.size());
  sigmas.reserve(samples.size());
  for (const Sample &s : samples) {
    const float sigma = sigma_of(s, c), e = std::fabs(s.error);
    r.within1 += e <= sigma;
    r.within2 += e <= 2 * sigma;
    errors.push_back(e);
    sigmas.push_back(sigma);
  }
  const double n = double(std::max<std::size_t>(samples.size(), 1));
  r.within1 /= n;
  r.within2 /= n;
  auto median = [](std::vector<float> &v) {
    if (v.empty())
      return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return double(v[v.size() / 2]);
  };
  r.median_error = median(errors);
  r.median_sigma = median(sigmas);
  return r;
}

// The gains whose sigma covers the errors as a Gaussian would: 68.3% within 1 sigma and
// 95.4% within 2 (least squares over a log grid, then a finer one around the best). Not
// maximum likelihood: the errors have heavy tails (edges, thin lines), which a Gaussian
// likelihood answers with a sigma too large for most pixels.
polar::ConfidenceCalibration fit(const std::vector<Sample> &all) {
  std::vector<Sample> samples;
  const std::size_t stride = std::max<std::size_t>(all.size() / 200000, 1);
  for (std::size_t i = 0; i < all.size(); i += stride)
    samples.push_back(all[i]);
  auto misfit = [&](polar::ConfidenceCalibration c) {
    const Coverage r = coverage(samples, c);
    return std::pow(r.within1 - 0.683, 2) + std::pow(r.within2 - 0.954, 2);
  };
  polar::ConfidenceCalibration best{1.0, 0.01};
  double best_misfit = misfit(best);
  auto search = [&](double n_lo, double n_hi, double s_lo, double s_hi, int steps) {
    for (int i = 0; i <= steps; ++i)
      for (int j = 0; j <= steps; ++j) {
        const polar::ConfidenceCalibration c{n_lo * std::pow(n_hi / n_lo, double(i) / steps),
                                             s_lo * std::pow(s_hi / s_lo, double(j) / steps)};
        if (const double m = misfit(c); m < best_misfit) {
          best_misfit = m;
          best = c;
        }
      }
  };
  search(0.1, 8.0, 0.01, 8.0, 24);
  search(best.noise_gain / 1.25, best.noise_gain * 1.25, best.structure_gain / 1.25, best.structure_gain * 1.25, 12);
  return best;
}

int parse_int(const char *flag, const char *text, int lo, int hi) {
  char *end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (!end || *end || v < lo || v > hi) {
    std::fprintf(stderr, "%s: '%s' is not an integer in [%d, %d]\n", flag, text, lo, hi);
    std::exit(2);
  }
  return int(v);
}

} // namespace

int main(int argc, char **argv) {
  int size = 256, check_from = 101, check_to = 103;
  bool do_fit = false, pfadn = true;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--size") && has_value)
      size = parse_int("--size", argv[++i], 32, 2048) & ~1;
    else if (!std::strcmp(argv[i], "--fit"))
      do_fit = true;
    else if (!std::strcmp(argv[i], "--no-pfadn"))
      pfadn = false;
    else if (!std::strcmp(argv[i], "--seeds") && has_value) {
      const std::string s = argv[++i];
      const auto dots = s.find("..");
      if (dots == std::string::npos) {
        std::fprintf(stderr, "--seeds: '%s' is not A..B\n", s.c_str());
        return 2;
      }
      check_from = parse_int("--seeds", s.substr(0, dots).c_str(), 0, 1000000);
      check_to = parse_int("--seeds", s.substr(dots + 2).c_str(), check_from, 1000000);
    } else {
      std::fprintf(stderr, "usage: %s [--size N] [--fit] [--seeds A..B] [--no-pfadn]\n", argv[0]);
      return 2;
    }
  }
  const polar::kernels::KernelSet kernels = polar::kernels::select_kernel_set();
  std::vector<std::string> methods = polar::classical_methods();
  if (pfadn)
    methods.push_back("pfadn");

  const std::vector<Capture> check = render_captures(size, check_from, check_to);
  const std::vector<Capture> fit_set = do_fit ? render_captures(size, 1, 3) : std::vector<Capture>{};
  std::printf("scenes %zu x %dx%d (check seeds %d..%d%s), noise of the IMX250MZR model, exposures 1 and 0.25 at 0 dB, "
              "0.25 at 12 dB\n",
              check.size(), size, size, check_from, check_to, do_fit ? ", fit seeds 1..3" : "");
  std::printf("\n%-11s %9s %8s %8s %10s %10s   %s\n", "method", "pixels", "+-1 sig", "+-2 sig", "med err", "med sig",
              "calibration (noise, structure)");
  int failures = 0;
  for (const std::string &method : methods) {
    bool ok = false;
    polar::ConfidenceCalibration calibration = polar::confidence_calibration(method);
    if (do_fit) {
      const std::vector<Sample> fit_samples = collect(fit_set, method, kernels, ok);
      if (!ok) {
        ++failures;
        continue;
      }
      calibration = fit(fit_samples);
    }
    const std::vector<Sample> samples = collect(check, method, kernels, ok);
    if (!ok) {
      ++failures;
      continue;
    }
    const Coverage c = coverage(samples, calibration);
    std::printf("%-11s %9zu %7.1f%% %7.1f%% %8.2f deg %7.2f deg   {%.2f, %.2f}%s\n", method.c_str(), samples.size(),
                100 * c.within1, 100 * c.within2, c.median_error * 180 / std::numbers::pi,
                c.median_sigma * 180 / std::numbers::pi, calibration.noise_gain, calibration.structure_gain,
                do_fit ? " (fitted)" : " (shipped)");
  }
  // What the planes cost polard per frame: one full-resolution frame, one thread.
  {
    const auto full = render_captures(512, 1, 1).front();
    polar::PolarPlanes planes;
    polar::DemosaicSettings settings;
    settings.threads = 1;
    auto bilinear = polar::make_demosaicer(settings, kernels, nullptr);
    polar::ImageF mosaic(2448, 2048);
    for (int y = 0; y < 2048; ++y)
      for (int x = 0; x < 2448; ++x)
        mosaic.at(x, y) = full.mosaic.at(x % 512, y % 512);
    if (!bilinear || !(*bilinear)->run(mosaic, polar::MosaicPhase{}, planes)) {
      std::fprintf(stderr, "the timing frame did not demosaic\n");
      return 1;
    }
    std::vector<double> ms;
    for (int run = 0; run < 5; ++run) {
      const auto t0 = std::chrono::steady_clock::now();
      if (!polar::compute_confidence({&mosaic, 0.0, 12}, {}, polar::confidence_calibration("bilinear"), planes))
        return 1;
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    std::printf("\ncompute_confidence (validity + sigma), 2448x2048, one thread: %.1f ms (median of 5, min %.1f)\n",
                ms[2], ms[0]);
  }
  return failures ? 1 : 0;
}
