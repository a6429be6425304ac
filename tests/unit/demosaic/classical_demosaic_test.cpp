// The classical demosaicers on mosaics rendered here from analytic polarization fields
// (I_theta = (S0 + S1 cos 2theta + S2 sin 2theta) / 2 per pixel), in every phase, and
// against deliberately naive per-pixel re-implementations of each method.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/mosaic_phase.h"
#include "core/stokes.h"
#include "demosaic/bicubic.h"
#include "demosaic/demosaicer.h"
#include "kernels/kernel_set.h"
#include "random_frames.h"

namespace polar {
namespace {

constexpr double kPi = 3.14159265358979323846;
const MosaicPhase kPhases[] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};

double aolp_distance(double a, double b) {
  double d = std::fmod(std::fabs(a - b), kPi);
  return std::min(d, kPi - d);
}

using Field = std::function<Stokes(double x, double y)>;

// What a sensor in `phase` delivers for `field`, sampled at the pixel centres.
ImageF render(int width, int height, MosaicPhase phase, const Field &field) {
  ImageF m(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      m.at(x, y) = intensity_through_filter(field(x, y), phase.filter_at(x, y));
  return m;
}

// The tests run the selected tier (POLAR_KERNEL_TIER lowers it) unless given another.
std::unique_ptr<Demosaicer> make(const std::string &method,
                                 const kernels::KernelSet &set = kernels::select_kernel_set()) {
  auto d = make_classical_demosaicer(method, set);
  EXPECT_TRUE(d.ok()) << d.message();
  return d.ok() ? std::move(d).value() : nullptr;
}

PolarPlanes run(const std::string &method, const ImageF &mosaic, MosaicPhase phase,
                const kernels::KernelSet &set = kernels::select_kernel_set()) {
  PolarPlanes out;
  auto d = make(method, set);
  const Status s = d->demosaic(mosaic, phase, out);
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(out.width(), mosaic.width());
  EXPECT_EQ(out.height(), mosaic.height());
  for (const ImageF *p : {&out.aolp, &out.dolp, &out.s1, &out.s2}) {
    EXPECT_EQ(p->width(), mosaic.width());
    EXPECT_EQ(p->height(), mosaic.height());
  }
  return out;
}

std::string where(const std::string &method, MosaicPhase phase, int x, int y) {
  return method + " phase " + phase.name() + " at (" + std::to_string(x) + ", " + std::to_string(y) + ")";
}

// Largest |out - truth| per plane over the pixels at least `border` from every edge.
struct Errors {
  double s0 = 0, s1 = 0, s2 = 0, aolp = 0, dolp = 0;
  double aolp_mean = 0;
};
Errors errors(const PolarPlanes &out, const Field &field, int border) {
  Errors e;
  long count = 0;
  for (int y = border; y < out.height() - border; ++y)
    for (int x = border; x < out.width() - border; ++x) {
      const Stokes t = field(x, y);
      const double p = std::hypot(double(t.s1), double(t.s2));
      const double true_aolp = 0.5 * std::atan2(double(t.s2), double(t.s1));
      e.s0 = std::max(e.s0, std::fabs(double(out.s0.at(x, y)) - t.s0));
      e.s1 = std::max(e.s1, std::fabs(double(out.s1.at(x, y)) - t.s1));
      e.s2 = std::max(e.s2, std::fabs(double(out.s2.at(x, y)) - t.s2));
      e.dolp = std::max(e.dolp, std::fabs(out.dolp.at(x, y) - std::min(p / double(t.s0), 1.0)));
      const double da = aolp_distance(out.aolp.at(x, y), true_aolp);
      e.aolp = std::max(e.aolp, da);
      e.aolp_mean += da;
      ++count;
    }
  e.aolp_mean /= double(std::max(count, 1L));
  return e;
}

// ---------------------------------------------------------------------------------
// Naive per-pixel references: each channel interpolated at its true sub-pixel position
// on its own sparse grid with clamped (replicated) sample indices.

// Value of the channel whose samples sit at (px + 2i, py + 2j) at delivered pixel (x, y),
// interpolated separably with `kernel` of support `radius` samples.
double interpolate_channel(const ImageF &m, int px, int py, double x, double y, double radius,
                           const std::function<double(double)> &kernel) {
  const int nx = m.width() / 2, ny = m.height() / 2;
  const double gx = (x - px) / 2.0, gy = (y - py) / 2.0; // position in samples
  double sum = 0;
  for (int j = int(std::floor(gy - radius)) + 1; j <= int(std::floor(gy + radius)); ++j)
    for (int i = int(std::floor(gx - radius)) + 1; i <= int(std::floor(gx + radius)); ++i) {
      const double w = kernel(gx - i) * kernel(gy - j);
      if (w == 0)
        continue;
      const int ci = std::clamp(i, 0, nx - 1), cj = std::clamp(j, 0, ny - 1);
      sum += w * m.at(px + 2 * ci, py + 2 * cj);
    }
  return sum;
}

Stokes naive_separable(const ImageF &m, MosaicPhase phase, int x, int y, double radius,
                       const std::function<double(double)> &kernel) {
  double v[4];
  for (FilterAngle f : {FilterAngle::Deg0, FilterAngle::Deg45, FilterAngle::Deg90, FilterAngle::Deg135}) {
    int px, py;
    phase.position_of(f, px, py);
    v[int(f)] = interpolate_channel(m, px, py, x, y, radius, kernel);
  }
  return stokes_from_intensities(float(v[0]), float(v[1]), float(v[2]), float(v[3]));
}

double linear_kernel(double t) { return std::max(0.0, 1.0 - std::fabs(t)); }
double cubic_kernel(double t) {
  const double a = -0.5, x = std::fabs(t);
  if (x <= 1)
    return ((a + 2) * x - (a + 3)) * x * x + 1;
  if (x < 2)
    return ((a * x - 5 * a) * x + 8 * a) * x - 4 * a;
  return 0;
}

// Superpixel by OpenCV: quarter-resolution Stokes, cv::resize x2 with INTER_LINEAR.
void opencv_superpixel(const ImageF &m, MosaicPhase phase, cv::Mat planes[3]) {
  const int cw = m.width() / 2, ch = m.height() / 2;
  cv::Mat cells[3];
  for (auto &c : cells)
    c.create(ch, cw, CV_32F);
  int p[4][2];
  for (int f = 0; f < 4; ++f)
    phase.position_of(FilterAngle(f), p[f][0], p[f][1]);
  for (int j = 0; j < ch; ++j)
    for (int i = 0; i < cw; ++i) {
      auto at = [&](int f) { return m.at(2 * i + p[f][0], 2 * j + p[f][1]); };
      const Stokes s = stokes_from_intensities(at(0), at(1), at(2), at(3));
      cells[0].at<float>(j, i) = s.s0;
      cells[1].at<float>(j, i) = s.s1;
      cells[2].at<float>(j, i) = s.s2;
    }
  for (int k = 0; k < 3; ++k)
    cv::resize(cells[k], planes[k], cv::Size(m.width(), m.height()), 0, 0, cv::INTER_LINEAR);
}

void expect_stokes_near(const PolarPlanes &out, int x, int y, const Stokes &want, double tol,
                        const std::string &context) {
  ASSERT_NEAR(out.s0.at(x, y), want.s0, tol) << context;
  ASSERT_NEAR(out.s1.at(x, y), want.s1, tol) << context;
  ASSERT_NEAR(out.s2.at(x, y), want.s2, tol) << context;
}

// ---------------------------------------------------------------------------------

TEST(DemosaicFactory, KnowsItsMethodsAndListsThemOnError) {
  const auto methods = classical_methods();
  for (const char *m : {"superpixel", "bilinear", "bicubic", "ic"})
    EXPECT_NE(std::find(methods.begin(), methods.end(), m), methods.end()) << m;
  for (const auto &m : methods) {
    auto d = make_classical_demosaicer(m, kernels::select_kernel_set());
    ASSERT_TRUE(d.ok()) << d.message();
    EXPECT_EQ((*d)->name(), m);
  }
  auto bad = make_classical_demosaicer("bilinaer", kernels::select_kernel_set());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("'bilinaer'"), std::string::npos) << bad.message();
  for (const auto &m : methods)
    EXPECT_NE(bad.message().find(m), std::string::npos) << bad.message();
}

TEST(DemosaicFactory, RefusesAKernelSetWithoutTables) {
  auto made = make_classical_demosaicer("bilinear", kernels::KernelSet{});
  ASSERT_FALSE(made.ok());
  EXPECT_NE(made.message().find("kernel set"), std::string::npos) << made.message();
}

TEST(DemosaicSize, OddOrTooSmallIsRejectedWithTheSize) {
  for (auto [w, h] : {std::pair{3, 4}, {4, 3}, {1, 1}, {2, 1}, {0, 0}, {0, 2}, {5, 5}}) {
    const ImageF m(w, h, 0.5f);
    const Status s = check_mosaic_size(m);
    ASSERT_FALSE(s.ok());
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    EXPECT_NE(s.message().find(size), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("even"), std::string::npos) << s.message();
    for (const auto &method : classical_methods()) {
      PolarPlanes out;
      const Status d = make(method)->demosaic(m, {}, out);
      EXPECT_FALSE(d.ok()) << method << " accepted " << size;
      EXPECT_EQ(d.message(), s.message());
    }
  }
  EXPECT_TRUE(check_mosaic_size(ImageF(2, 2)).ok());
  EXPECT_TRUE(check_mosaic_size(ImageF(2448, 2048)).ok());
}

// A uniform polarization field is recovered exactly by every method, in every phase, at
// every size down to one 2x2 cell, borders included.
TEST(DemosaicAnalytic, ConstantStokesIsRecoveredExactly) {
  const Stokes truth = stokes_from_polarization(1.3f, 0.4f, 0.6f);
  const Field field = [&](double, double) { return truth; };
  for (const auto &method : classical_methods())
    for (MosaicPhase phase : kPhases)
      for (auto [w, h] : {std::pair{2, 2}, {4, 2}, {2, 6}, {6, 4}, {18, 10}, {64, 48}}) {
        SCOPED_TRACE(method + " " + phase.name() + " " + std::to_string(w) + "x" + std::to_string(h));
        const PolarPlanes out = run(method, render(w, h, phase, field), phase);
        const Errors e = errors(out, field, 0);
        EXPECT_LT(e.s0, 2e-6);
        EXPECT_LT(e.s1, 2e-6);
        EXPECT_LT(e.s2, 2e-6);
        EXPECT_LT(e.aolp, 5e-6);
        EXPECT_LT(e.dolp, 5e-6);
      }
}

// AoLP at +-90°: exactly vertical light is reported as -pi/2, never +pi/2; just inside
// the range stays where it is.
TEST(DemosaicAnalytic, AolpWrapsAtPlusMinusNinetyDegrees) {
  for (const auto &method : classical_methods()) {
    const Field vertical = [](double, double) { return Stokes{1.0f, -0.5f, 0.0f}; };
    const PolarPlanes out = run(method, render(8, 6, {}, vertical), {});
    for (float a : out.aolp.span())
      ASSERT_EQ(a, -kernels::kAolpHalfTurn) << method;
    for (double angle : {kPi / 2 - 0.01, -kPi / 2 + 0.01}) {
      const Field near = [&](double, double) { return stokes_from_polarization(1.0f, float(angle), 0.8f); };
      const PolarPlanes o = run(method, render(8, 6, {}, near), {});
      for (float a : o.aolp.span()) {
        ASSERT_NEAR(a, angle, 2e-5) << method;
        ASSERT_LT(a, kernels::kAolpHalfTurn);
        ASSERT_GE(a, -kernels::kAolpHalfTurn);
      }
    }
  }
}

// Linear fields: interpolating a linear function at the right positions is exact, so
// bilinear, bicubic and IC (whichever direction it picks) recover S0, S1, S2 exactly away
// from the borders (IC's second pass reads first-pass values 3 pixels away: 6).
// A method that mislocates a channel by one pixel fails here.
TEST(DemosaicAnalytic, LinearFieldsAreExactInTheInterior) {
  const Field ramp = [](double x, double y) {
    return Stokes{float(0.6 + 0.011 * x + 0.007 * y), float(0.1 + 0.003 * x - 0.002 * y),
                  float(-0.05 + 0.002 * x + 0.004 * y)};
  };
  for (MosaicPhase phase : kPhases) {
    const ImageF m = render(40, 30, phase, ramp);
    for (auto [method, border] : {std::pair{"bilinear", 1}, {"bicubic", 3}, {"ic", 6}}) {
      SCOPED_TRACE(std::string(method) + " " + phase.name());
      const Errors e = errors(run(method, m, phase), ramp, border);
      EXPECT_LT(e.s0, 1e-5);
      EXPECT_LT(e.s1, 1e-5);
      EXPECT_LT(e.s2, 1e-5);
    }
  }
}

// Superpixel: a cell's four samples sit at four positions, so a gradient of S0 leaks
// into S1/S2 (the instantaneous-field-of-view error) and one of S1/S2 into S0. With
// S1, S2 constant, S0 is still exact at the cell centres and, upsampled linearly,
// everywhere away from the outer half cell.
TEST(DemosaicAnalytic, SuperpixelRecoversAnS0RampInTheInterior) {
  const Field ramp = [](double x, double y) { return Stokes{float(0.6 + 0.011 * x + 0.007 * y), 0.1f, -0.05f}; };
  for (MosaicPhase phase : kPhases) {
    const Errors e = errors(run("superpixel", render(40, 30, phase, ramp), phase), ramp, 1);
    EXPECT_LT(e.s0, 1e-5) << phase.name();
  }
}

// Keys' cubic (a = -1/2) reproduces quadratics, also along IC's chosen directions;
// bilinear does not.
TEST(DemosaicAnalytic, QuadraticFieldsAreExactForTheCubicMethodsOnly) {
  const Field bowl = [](double x, double y) {
    const double q = 0.0004 * (x - 17) * (x - 17) + 0.0003 * (y - 9) * (y - 9) + 0.0002 * x * y;
    return Stokes{float(0.8 + q), float(0.2 * q - 0.05), float(0.1 - 0.3 * q)};
  };
  for (MosaicPhase phase : kPhases) {
    const ImageF m = render(36, 28, phase, bowl);
    for (auto [method, border] : {std::pair{"bicubic", 3}, {"ic", 6}}) {
      const Errors cubic = errors(run(method, m, phase), bowl, border);
      EXPECT_LT(cubic.s0, 2e-5) << method << " " << phase.name();
      EXPECT_LT(cubic.s1, 2e-5) << method << " " << phase.name();
      EXPECT_LT(cubic.s2, 2e-5) << method << " " << phase.name();
    }
    const Errors linear = errors(run("bilinear", m, phase), bowl, 3);
    EXPECT_GT(linear.s0, 1e-4) << phase.name() << ": the quadratic test field is too flat";
  }
}

// A slowly turning AoLP over a textured intensity: every method stays close.
TEST(DemosaicAnalytic, SmoothAolpFieldHasSmallError) {
  const Field smooth = [](double x, double y) {
    const double aolp = 1.2 * std::sin(0.031 * x + 0.4) * std::cos(0.023 * y);
    const double s0 = 1.0 + 0.3 * std::sin(0.05 * x - 0.03 * y);
    return stokes_from_polarization(float(s0), float(aolp), float(0.5 + 0.2 * std::cos(0.02 * (x + y))));
  };
  const double max_mean_deg[] = {0.5, 0.1, 0.05, 0.05}; // superpixel, bilinear, bicubic, ic
  const std::string methods[] = {"superpixel", "bilinear", "bicubic", "ic"};
  for (int k = 0; k < 4; ++k)
    for (MosaicPhase phase : kPhases) {
      const Errors e = errors(run(methods[k], render(96, 80, phase, smooth), phase), smooth, 4);
      EXPECT_LT(e.aolp_mean * 180 / kPi, max_mean_deg[k]) << methods[k] << " " << phase.name();
      EXPECT_LT(e.aolp * 180 / kPi, 5 * max_mean_deg[k]) << methods[k] << " " << phase.name();
      EXPECT_LT(e.dolp, 0.02) << methods[k] << " " << phase.name();
    }
}

// IC's point: across a sharp intensity edge of uniformly polarized light, interpolating
// along the edge instead of across it gives less false polarization than bicubic. At a
// diagonal edge both passes find same-side samples (about a third of bicubic's error);
// at an edge along the rows or columns the diagonal channel only has samples across the
// edge, so IC is no worse than bicubic there, and no better.
TEST(DemosaicAnalytic, IcFollowsEdgesWithLessFalsePolarizationThanBicubic) {
  const float dolp = 0.3f, aolp = 0.5f;
  struct Edge {
    const char *name;
    double nx, ny; // the edge is where nx * x + ny * y = c
  };
  for (const Edge edge : {Edge{"vertical", 1, 0}, {"horizontal", 0, 1}, {"falling diagonal", 1, 1},
                          {"rising diagonal", 1, -1}}) {
    const double c = edge.nx * 24.3 + edge.ny * 20.1; // through (24.3, 20.1)
    const Field step = [&](double x, double y) {
      return stokes_from_polarization(edge.nx * x + edge.ny * y < c ? 0.3f : 1.5f, aolp, dolp);
    };
    double false_dolp[2] = {0, 0};
    for (MosaicPhase phase : kPhases) {
      const ImageF m = render(48, 40, phase, step);
      int k = 0;
      for (const char *method : {"bicubic", "ic"}) {
        const PolarPlanes out = run(method, m, phase);
        for (int y = 8; y < 32; ++y)
          for (int x = 8; x < 40; ++x)
            false_dolp[k] += std::fabs(out.dolp.at(x, y) - dolp);
        ++k;
      }
    }
    std::printf("%-17s edge: mean |DoLP error| bicubic %.4f, ic %.4f\n", edge.name, false_dolp[0] / (4 * 24 * 32),
                false_dolp[1] / (4 * 24 * 32));
    EXPECT_GT(false_dolp[0], 0.01 * 4 * 24 * 32) << edge.name << ": the edge is not in the measured window";
    if (edge.nx != 0 && edge.ny != 0)
      EXPECT_LT(false_dolp[1], false_dolp[0] / 2.5) << edge.name;
    else
      EXPECT_LE(false_dolp[1], false_dolp[0] * (1 + 1e-6)) << edge.name;
  }
}

// The phase is honoured: a mosaic demosaiced with its own phase is close; with another
// the filters are swapped in pairs, which turns AoLP a into 45° - a, -45° - a or a + 90°.
// Around a = 0 all three are off by 25° or more.
TEST(DemosaicPhase, WrongPhaseFailsBadlyRightPhaseIsGood) {
  const Field smooth = [](double x, double y) {
    return stokes_from_polarization(1.0f, float(0.15 * std::sin(0.04 * x + 0.03 * y)), 0.6f);
  };
  for (const auto &method : classical_methods())
    for (MosaicPhase rendered : kPhases)
      for (MosaicPhase assumed : kPhases) {
        const Errors e = errors(run(method, render(48, 40, rendered, smooth), assumed), smooth, 2);
        const double mean_deg = e.aolp_mean * 180 / kPi;
        if (assumed == rendered)
          EXPECT_LT(mean_deg, 0.5) << method << " rendered " << rendered.name() << " assumed " << assumed.name();
        else
          EXPECT_GT(mean_deg, 30) << method << " rendered " << rendered.name() << " assumed " << assumed.name();
      }
}

// On arbitrary data, every pixel matches a naive per-pixel implementation of the method
// (borders and 2x2 included), with the kernels of `set`.
void expect_matches_naive_implementations(const kernels::KernelSet &set) {
  SCOPED_TRACE("kernel tier " + std::string(set.tier_name()));
  struct Method {
    std::string name;
    double radius;
    double (*kernel)(double);
  };
  const Method methods[] = {{"bilinear", 1.0, linear_kernel}, {"bicubic", 2.0, cubic_kernel}};
  for (auto [w, h] : {std::pair{2, 2}, {4, 4}, {2, 8}, {10, 6}, {34, 22}})
    for (MosaicPhase phase : kPhases) {
      const ImageF m = test::uniform_random_mosaic(w, h, unsigned(w * 1000 + h + phase.dx * 7 + phase.dy * 13));
      for (const Method &method : methods) {
        const PolarPlanes out = run(method.name, m, phase, set);
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x)
            expect_stokes_near(out, x, y, naive_separable(m, phase, x, y, method.radius, method.kernel), 2e-6,
                               where(method.name, phase, x, y));
      }
      cv::Mat ref[3];
      opencv_superpixel(m, phase, ref);
      const PolarPlanes out = run("superpixel", m, phase, set);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          expect_stokes_near(out, x, y, {ref[0].at<float>(y, x), ref[1].at<float>(y, x), ref[2].at<float>(y, x)}, 2e-6,
                             where("superpixel vs cv::resize", phase, x, y));
    }
}

TEST(DemosaicReference, MatchesNaiveImplementationsOnRandomMosaics) {
  expect_matches_naive_implementations(kernels::select_kernel_set());
}

// The same with every tier this CPU runs, not only the selected one.
TEST(DemosaicReference, EveryTierMatchesNaiveImplementations) {
  for (kernels::CpuTier t : {kernels::CpuTier::Generic, kernels::CpuTier::Avx2, kernels::CpuTier::Avx512})
    if (const auto set = kernels::kernel_set_for(t))
      expect_matches_naive_implementations(*set);
}

TEST(DemosaicReference, StokesIdentitiesHoldOnEveryPixel) {
  const ImageF m = test::uniform_random_mosaic(30, 26, 7u);
  for (const auto &method : classical_methods())
    for (MosaicPhase phase : kPhases) {
      const PolarPlanes out = run(method, m, phase);
      for (int y = 0; y < m.height(); ++y)
        for (int x = 0; x < m.width(); ++x) {
          const float s0 = out.s0.at(x, y), s1 = out.s1.at(x, y), s2 = out.s2.at(x, y);
          const float aolp = out.aolp.at(x, y), dolp = out.dolp.at(x, y);
          const std::string at = where(method, phase, x, y);
          ASSERT_TRUE(std::isfinite(aolp) && std::isfinite(dolp)) << at;
          ASSERT_GE(aolp, -kernels::kAolpHalfTurn) << at;
          ASSERT_LT(aolp, kernels::kAolpHalfTurn) << at;
          ASSERT_GE(dolp, 0.0f) << at;
          ASSERT_LE(dolp, 1.0f) << at;
          if (s0 <= kernels::kMinStokesS0) {
            ASSERT_EQ(dolp, 0.0f) << at; // bicubic may overshoot below zero
            continue;
          }
          if (std::hypot(s1, s2) >= s0)
            continue; // DoLP clamped to 1: the identities hold for the unclamped value only
          ASSERT_NEAR(s1, s0 * dolp * std::cos(2 * aolp), 2e-6) << at;
          ASSERT_NEAR(s2, s0 * dolp * std::sin(2 * aolp), 2e-6) << at;
        }
    }
}

// One object, frames of changing size: grown buffers carry nothing over.
TEST(DemosaicReuse, SameObjectGivesTheSameResultAcrossSizes) {
  const ImageF big = test::uniform_random_mosaic(40, 30, 1u), small = test::uniform_random_mosaic(6, 4, 2u);
  for (const auto &method : classical_methods()) {
    auto d = make(method);
    PolarPlanes first, other, again;
    ASSERT_TRUE(d->demosaic(big, {1, 0}, first).ok());
    ASSERT_TRUE(d->demosaic(small, {0, 1}, other).ok());
    ASSERT_TRUE(d->demosaic(big, {1, 0}, again).ok());
    const PolarPlanes fresh = run(method, small, {0, 1});
    auto expect_equal = [&](const PolarPlanes &a, const PolarPlanes &b) {
      const ImageF *pa[] = {&a.s0, &a.s1, &a.s2, &a.aolp, &a.dolp};
      const ImageF *pb[] = {&b.s0, &b.s1, &b.s2, &b.aolp, &b.dolp};
      for (int k = 0; k < 5; ++k) {
        ASSERT_EQ(pa[k]->width(), pb[k]->width());
        ASSERT_EQ(pa[k]->height(), pb[k]->height());
        for (std::size_t i = 0; i < pa[k]->size(); ++i)
          ASSERT_EQ(pa[k]->data()[i], pb[k]->data()[i]) << method << " plane " << k << " index " << i;
      }
    };
    expect_equal(first, again);
    expect_equal(other, fresh);
  }
}

TEST(DemosaicKernel, KeysKernelValues) {
  EXPECT_FLOAT_EQ(keys_cubic(0.0f), 1.0f);
  EXPECT_FLOAT_EQ(keys_cubic(0.5f), 9.0f / 16.0f);
  EXPECT_FLOAT_EQ(keys_cubic(-1.5f), -1.0f / 16.0f);
  EXPECT_FLOAT_EQ(keys_cubic(1.0f), 0.0f);
  EXPECT_FLOAT_EQ(keys_cubic(2.5f), 0.0f);
}

} // namespace
} // namespace polar
