// The row kernels of the classical demosaicers (kernels/demosaic_rows.h), every tier.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "kernels/kernel_set.h"

namespace polar {
namespace {

// ---------------------------------------------------------------------------------
// Each tier of the row kernels against the generic tier (which the classical demosaicer
// tests, tests/unit/demosaic/classical_demosaic_test.cpp, hold to naive per-pixel
// implementations with POLAR_KERNEL_TIER=generic), on awkward widths, with guards after
// every output.

class DemosaicRowTier : public ::testing::TestWithParam<kernels::CpuTier> {};

struct GuardedRow {
  static constexpr int kPad = 3, kGuard = 40;
  static constexpr float kSentinel = -777.0f;
  std::vector<float> data;
  int n;
  explicit GuardedRow(int n_) : data(std::size_t(n_ + kPad + kGuard), kSentinel), n(n_) {}
  float *begin() { return data.data() + kPad; }
  void fill(std::mt19937 &rng) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (auto &v : data)
      v = u(rng);
  }
  bool guard_intact() const {
    for (int g = 0; g < kGuard; ++g)
      if (data[std::size_t(kPad + n + g)] != kSentinel)
        return false;
    return true;
  }
};

void expect_rows_near(const GuardedRow &got, const GuardedRow &want, const std::string &what) {
  ASSERT_TRUE(got.guard_intact()) << what << " wrote past " << got.n << " values";
  for (int i = 0; i < got.n; ++i) {
    const float a = got.data[std::size_t(GuardedRow::kPad + i)], b = want.data[std::size_t(GuardedRow::kPad + i)];
    ASSERT_NEAR(a, b, 1e-6 * std::max(1.0f, std::fabs(b))) << what << " at index " << i << " of " << got.n;
  }
}

TEST_P(DemosaicRowTier, MatchesGenericTier) {
  using namespace kernels;
  const std::optional<KernelSet> set = kernel_set_for(GetParam());
  if (!set)
    GTEST_SKIP() << "tier " << tier_name(GetParam()) << " is not supported by this CPU or not built";
  const DemosaicRowKernels &k = *set->demosaic_rows;
  const DemosaicRowKernels &g = *demosaic_rows_generic();
  std::mt19937 rng(42);
  HalfSampleRoles roles;
  for (int l = 0; l < kRowBlock; ++l) { // arbitrary per-lane weights: lanes must not mix up
    roles.s1_diag[l] = float(l % 3) - 1;
    roles.s1_anti[l] = float(l % 5) * 0.5f;
    roles.s2_diag[l] = -float(l);
    roles.s2_anti[l] = 0.25f * float(l % 2);
  }
  for (int n : {2, 4, 14, 16, 18, 30, 34, 2448}) {
    for (const HalfSampleWeights &w : {HalfSampleWeights{{0.5f, 0}, 1}, HalfSampleWeights{{0.5625f, -0.0625f}, 2}}) {
      const std::string what = std::string(k.tier) + " taps " + std::to_string(w.taps) + " n " + std::to_string(n);
      GuardedRow rows[4] = {GuardedRow(n), GuardedRow(n), GuardedRow(n), GuardedRow(n)};
      for (auto &r : rows)
        r.fill(rng);
      const float *above[2] = {rows[0].begin(), rows[1].begin()};
      const float *below[2] = {rows[2].begin(), rows[3].begin()};
      GuardedRow vert_k(n), vert_g(n);
      k.vertical(above, below, w, vert_k.begin(), n);
      g.vertical(above, below, w, vert_g.begin(), n);
      expect_rows_near(vert_k, vert_g, what + " vertical");

      GuardedRow cur(n), vert(n);
      cur.fill(rng); // padding included: the kernels read +-3 beyond the row
      vert.fill(rng);
      GuardedRow out_k[3] = {GuardedRow(n), GuardedRow(n), GuardedRow(n)};
      GuardedRow out_g[3] = {GuardedRow(n), GuardedRow(n), GuardedRow(n)};
      k.half_sample_stokes(cur.begin(), vert.begin(), w, roles, out_k[0].begin(), out_k[1].begin(), out_k[2].begin(),
                           n);
      g.half_sample_stokes(cur.begin(), vert.begin(), w, roles, out_g[0].begin(), out_g[1].begin(), out_g[2].begin(),
                           n);
      for (int p = 0; p < 3; ++p)
        expect_rows_near(out_k[p], out_g[p], what + " half_sample_stokes S" + std::to_string(p));
    }
    const int cells = n / 2;
    const std::string what = std::string(k.tier) + " cells " + std::to_string(cells);
    GuardedRow in[4] = {GuardedRow(n), GuardedRow(n), GuardedRow(n), GuardedRow(n)};
    for (auto &r : in)
      r.fill(rng);
    GuardedRow cs_k[3] = {GuardedRow(cells), GuardedRow(cells), GuardedRow(cells)};
    GuardedRow cs_g[3] = {GuardedRow(cells), GuardedRow(cells), GuardedRow(cells)};
    k.cell_stokes(in[0].begin(), in[1].begin(), in[2].begin(), in[3].begin(), cells, cs_k[0].begin(), cs_k[1].begin(),
                  cs_k[2].begin());
    g.cell_stokes(in[0].begin(), in[1].begin(), in[2].begin(), in[3].begin(), cells, cs_g[0].begin(), cs_g[1].begin(),
                  cs_g[2].begin());
    for (int p = 0; p < 3; ++p)
      expect_rows_near(cs_k[p], cs_g[p], what + " cell_stokes S" + std::to_string(p));
    std::vector<float> blend_k(std::size_t(cells + 2)), blend_g(std::size_t(cells + 2));
    GuardedRow up_k(n), up_g(n);
    k.upsample_cells(in[0].begin(), in[1].begin(), cells, blend_k.data(), up_k.begin());
    g.upsample_cells(in[0].begin(), in[1].begin(), cells, blend_g.data(), up_g.begin());
    expect_rows_near(up_k, up_g, what + " upsample_cells");
  }
}

INSTANTIATE_TEST_SUITE_P(Tiers, DemosaicRowTier,
                         ::testing::Values(kernels::CpuTier::Generic, kernels::CpuTier::Avx2, kernels::CpuTier::Avx512),
                         [](const auto &info) { return std::string(kernels::tier_name(info.param)); });

} // namespace
} // namespace polar
