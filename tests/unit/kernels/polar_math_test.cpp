// Every compiled kernel tier of kernels/polar_math.h against the double-precision
// reference, on awkward lengths, unaligned starts and the inputs that break naive
// atan2/sqrt code (zeros, signed zeros, negatives, denormals, the largest floats).
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "kernels/kernel_set.h"
#include "kernels/polar_math.h"

namespace polar::kernels {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kAolpTolerance = 2e-6; // radians
constexpr double kDolpTolerance = 1e-6;

// AoLP has period pi: compare on the circle.
double aolp_distance(double a, double b) {
  double d = std::fmod(std::fabs(a - b), kPi);
  return std::min(d, kPi - d);
}

struct StokesArrays {
  std::vector<float> s0, s1, s2;
  std::size_t size() const { return s0.size(); }
  void push(float a, float b, float c) {
    s0.push_back(a);
    s1.push_back(b);
    s2.push_back(c);
  }
};

// Values the demosaicers produce (S0 in [0, 2] with some noise below 0, |S1|, |S2| up
// to a bit above S0), with about 2% replaced by awkward special cases.
StokesArrays typical_inputs(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> s0(-0.2f, 2.2f), s12(-1.3f, 1.3f), pick(0.0f, 1.0f);
  const float specials[] = {0.0f, -0.0f, 1e-12f,      -1e-12f, FLT_MIN, std::numeric_limits<float>::denorm_min(),
                            1.0f, -1.0f, kMinStokesS0};
  std::uniform_int_distribution<int> special(0, int(std::size(specials)) - 1);
  StokesArrays a;
  for (std::size_t i = 0; i < n; ++i) {
    float v0 = s0(rng), v1 = s12(rng), v2 = s12(rng);
    if (pick(rng) < 0.02f) {
      v0 = specials[special(rng)];
      v1 = specials[special(rng)];
      v2 = specials[special(rng)];
    }
    a.push(v0, v1, v2);
  }
  return a;
}

// Sign, mantissa and exponent uniform over all finite floats, denormals included.
StokesArrays full_range_inputs(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> mantissa(1.0f, 2.0f);
  std::uniform_int_distribution<int> exponent(-149, 127), sign(0, 1);
  auto draw = [&] {
    const float v = std::ldexp(mantissa(rng), exponent(rng) - 1);
    return std::isfinite(v) ? (sign(rng) ? -v : v) : FLT_MAX;
  };
  StokesArrays a;
  for (std::size_t i = 0; i < n; ++i) {
    const float v0 = draw(), v1 = draw(), v2 = draw();
    a.push(v0, v1, v2);
  }
  return a;
}

// Runs `k` on `in` starting one float past an aligned boundary (so no tier may assume
// alignment) with sentinels after the end (so no tier may write past n).
void run(const PolarMathKernels &k, const StokesArrays &in, std::vector<float> &aolp, std::vector<float> &dolp) {
  constexpr std::size_t kGuard = 64;
  constexpr float kSentinel = 12345.0f;
  const std::size_t n = in.size();
  std::vector<float> s0(n + 1), s1(n + 1), s2(n + 1), a(n + 1 + kGuard, kSentinel), d(n + 1 + kGuard, kSentinel);
  std::copy(in.s0.begin(), in.s0.end(), s0.begin() + 1);
  std::copy(in.s1.begin(), in.s1.end(), s1.begin() + 1);
  std::copy(in.s2.begin(), in.s2.end(), s2.begin() + 1);
  k.stokes_to_aolp_dolp(s0.data() + 1, s1.data() + 1, s2.data() + 1, a.data() + 1, d.data() + 1, n);
  EXPECT_EQ(a[0], kSentinel) << k.tier << " wrote before aolp[0]";
  EXPECT_EQ(d[0], kSentinel) << k.tier << " wrote before dolp[0]";
  for (std::size_t g = 0; g < kGuard; ++g) {
    ASSERT_EQ(a[n + 1 + g], kSentinel) << k.tier << " wrote aolp[" << n + g << "] with n = " << n;
    ASSERT_EQ(d[n + 1 + g], kSentinel) << k.tier << " wrote dolp[" << n + g << "] with n = " << n;
  }
  aolp.assign(a.begin() + 1, a.begin() + 1 + std::ptrdiff_t(n));
  dolp.assign(d.begin() + 1, d.begin() + 1 + std::ptrdiff_t(n));
}

// Range and NaN checks that hold for every tier, the reference included.
void expect_in_range(const PolarMathKernels &k, const StokesArrays &in, const std::vector<float> &aolp,
                     const std::vector<float> &dolp) {
  for (std::size_t i = 0; i < in.size(); ++i) {
    const bool ok = aolp[i] >= -kAolpHalfTurn && aolp[i] < kAolpHalfTurn && dolp[i] >= 0.0f && dolp[i] <= 1.0f &&
                    (in.s0[i] > kMinStokesS0 || dolp[i] == 0.0f);
    ASSERT_TRUE(ok) << k.tier << " at index " << i << ": S = (" << in.s0[i] << ", " << in.s1[i] << ", " << in.s2[i]
                    << ") gave AoLP " << aolp[i] << ", DoLP " << dolp[i];
  }
}

void expect_matches_reference(const PolarMathKernels &k, const StokesArrays &in) {
  std::vector<float> ref_aolp, ref_dolp, aolp, dolp;
  run(polar_math_reference(), in, ref_aolp, ref_dolp);
  run(k, in, aolp, dolp);
  expect_in_range(polar_math_reference(), in, ref_aolp, ref_dolp);
  expect_in_range(k, in, aolp, dolp);
  for (std::size_t i = 0; i < in.size(); ++i) {
    const double da = aolp_distance(aolp[i], ref_aolp[i]);
    const double dd = std::fabs(double(dolp[i]) - double(ref_dolp[i]));
    ASSERT_TRUE(da <= kAolpTolerance && dd <= kDolpTolerance)
        << k.tier << " differs from the reference at index " << i << " of " << in.size() << ": S = (" << in.s0[i]
        << ", " << in.s1[i] << ", " << in.s2[i] << ")\n  AoLP " << aolp[i] << " vs " << ref_aolp[i] << " (|d| = " << da
        << " rad)\n  DoLP " << dolp[i] << " vs " << ref_dolp[i] << " (|d| = " << dd << ")";
  }
}

class PolarMathTier : public ::testing::TestWithParam<CpuTier> {
protected:
  const PolarMathKernels *kernels() {
    const std::optional<KernelSet> set = kernel_set_for(GetParam());
    return set ? set->polar_math : nullptr;
  }
};

#define POLAR_KERNELS_OR_SKIP(k)                                                                                       \
  const PolarMathKernels *k = kernels();                                                                               \
  if (!k)                                                                                                              \
    GTEST_SKIP() << "tier " << tier_name(GetParam()) << " is not supported by this CPU or not built";

TEST_P(PolarMathTier, MatchesReferenceOnAwkwardLengths) {
  POLAR_KERNELS_OR_SKIP(k);
  for (std::size_t n : {0u, 1u, 7u, 15u, 17u, 1000003u}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    expect_matches_reference(*k, typical_inputs(n, 1234u + unsigned(n)));
  }
}

TEST_P(PolarMathTier, MatchesReferenceOverTheWholeFloatRange) {
  POLAR_KERNELS_OR_SKIP(k);
  expect_matches_reference(*k, full_range_inputs(200003, 99u));
}

TEST_P(PolarMathTier, SpecialCasesExactly) {
  POLAR_KERNELS_OR_SKIP(k);
  struct Case {
    float s0, s1, s2, aolp, dolp;
  };
  const float q = 0.785398163f; // pi/4
  const float big = FLT_MAX, tiny = std::numeric_limits<float>::denorm_min();
  const Case cases[] = {
      {2, 1, 0, 0, 0.5f},                          // horizontal
      {1, 0, 1, q, 1},                             // 45°
      {1, 0, -1, -q, 1},                           // -45°
      {1, -1, 0, -kAolpHalfTurn, 1},               // vertical: +90° is reported as -90°
      {1, -1, -0.0f, -kAolpHalfTurn, 1},           // ... whatever the sign of zero
      {1, -1, 1e-30f, -kAolpHalfTurn, 1},          // just below +90°: rounds to the wrap
      {0, 0, 0, 0, 0},                             // no light at all
      {-0.0f, -0.0f, -0.0f, -kAolpHalfTurn, 0},    // atan2(-0, -0) = -pi, as std::atan2
      {-1, 0.5f, 0, 0, 0},                         // negative S0: no DoLP
      {kMinStokesS0, 1, 0, 0, 0},                  // S0 at the threshold: no DoLP
      {1, 3, 4, 0.5f * std::atan2(4.0f, 3.0f), 1}, // DoLP 5 clamps to 1
      {big, big, big, 0.5f * q, 1},                // sqrt(2) * FLT_MAX / FLT_MAX clamps
      {big, big, 0, 0, 1},                         // DoLP exactly 1 at the largest float
      {1, tiny, tiny, 0.5f * q, 0},                // denormals keep their angle
      {big, -big, -big, -1.5f * q, 1},             // -135° / 2
  };
  std::vector<float> aolp(1), dolp(1);
  for (const Case &c : cases) {
    k->stokes_to_aolp_dolp(&c.s0, &c.s1, &c.s2, aolp.data(), dolp.data(), 1);
    SCOPED_TRACE(std::string(k->tier) + " S = (" + std::to_string(c.s0) + ", " + std::to_string(c.s1) + ", " +
                 std::to_string(c.s2) + ")");
    EXPECT_NEAR(aolp[0], c.aolp, 5e-7);
    EXPECT_GE(aolp[0], -kAolpHalfTurn);
    EXPECT_LT(aolp[0], kAolpHalfTurn);
    EXPECT_NEAR(dolp[0], c.dolp, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Tiers, PolarMathTier, ::testing::Values(CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512),
                         [](const auto &info) { return std::string(tier_name(info.param)); });

TEST(PolarMathReference, SpecialCases) {
  const float s0[] = {2, 1, 1, 0, -1};
  const float s1[] = {1, 0, -1, 0, 0.5f};
  const float s2[] = {0, 1, 0, 0, 0};
  float aolp[5], dolp[5];
  polar_math_reference().stokes_to_aolp_dolp(s0, s1, s2, aolp, dolp, 5);
  EXPECT_FLOAT_EQ(aolp[0], 0);
  EXPECT_FLOAT_EQ(dolp[0], 0.5f);
  EXPECT_FLOAT_EQ(aolp[1], 0.785398163f);
  EXPECT_FLOAT_EQ(dolp[1], 1);
  EXPECT_EQ(aolp[2], -kAolpHalfTurn);
  EXPECT_EQ(dolp[3], 0);
  EXPECT_EQ(dolp[4], 0);
}

// Whole planes through a table: every pixel as the table computes it, rows alone too.
TEST(PolarMathPlanes, ComputeAolpDolpUsesTheGivenTableOnEveryRow) {
  const KernelSet set = select_kernel_set();
  PolarPlanes planes;
  planes.resize(37, 5);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 2.0f);
  for (ImageF *p : {&planes.s0, &planes.s1, &planes.s2})
    for (float &v : p->span())
      v = u(rng);
  planes.aolp = ImageF();
  planes.dolp = ImageF();
  compute_aolp_dolp(*set.polar_math, planes);
  ASSERT_EQ(planes.aolp.width(), 37);
  ASSERT_EQ(planes.dolp.height(), 5);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 37; ++x) {
      float a = 0, d = 0;
      set.polar_math->stokes_to_aolp_dolp(&planes.s0.at(x, y), &planes.s1.at(x, y), &planes.s2.at(x, y), &a, &d, 1);
      ASSERT_EQ(planes.aolp.at(x, y), a) << x << "," << y;
      ASSERT_EQ(planes.dolp.at(x, y), d) << x << "," << y;
    }
  PolarPlanes rows = planes;
  for (float &v : rows.aolp.span())
    v = -7.0f;
  compute_aolp_dolp_rows(polar_math_reference(), rows, 1, 3);
  for (int x = 0; x < 37; ++x) {
    EXPECT_EQ(rows.aolp.at(x, 0), -7.0f);
    EXPECT_EQ(rows.aolp.at(x, 3), -7.0f);
    float a = 0, d = 0;
    polar_math_reference().stokes_to_aolp_dolp(&rows.s0.at(x, 2), &rows.s1.at(x, 2), &rows.s2.at(x, 2), &a, &d, 1);
    EXPECT_EQ(rows.aolp.at(x, 2), a);
  }
}

} // namespace
} // namespace polar::kernels
