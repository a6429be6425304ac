// make_demosaicer(): the one factory of the pipeline and polarctl. Each method it builds
// gives what the method itself gives, frames submitted together complete in order (also
// when one of them is refused), and bad settings are refused with a message that names
// them.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "demosaic/demosaic_factory.h"
#include "demosaic/demosaicer.h"
#include "demosaic/pfadn/model_file.h"
#include "demosaic/pfadn/pfadn_demosaicer.h"
#include "kernels/kernel_set.h"
#include "random_frames.h"

namespace polar {
namespace {

bool same_bits(const ImageF &a, const ImageF &b) {
  return a.width() == b.width() && a.height() == b.height() &&
         std::memcmp(a.data(), b.data(), a.bytes()) == 0;
}

void expect_same_planes(const PolarPlanes &a, const PolarPlanes &b, const std::string &what) {
  EXPECT_TRUE(same_bits(a.s0, b.s0)) << what << ": S0";
  EXPECT_TRUE(same_bits(a.s1, b.s1)) << what << ": S1";
  EXPECT_TRUE(same_bits(a.s2, b.s2)) << what << ": S2";
  EXPECT_TRUE(same_bits(a.aolp, b.aolp)) << what << ": AoLP";
  EXPECT_TRUE(same_bits(a.dolp, b.dolp)) << what << ": DoLP";
}

DemosaicSettings settings_for(const std::string &method, int threads = 2) {
  DemosaicSettings s;
  s.method = method;
  s.threads = threads;
  return s;
}

TEST(DemosaicFactory, EveryClassicalMethodGivesWhatTheMethodItselfGives) {
  const kernels::KernelSet kernels = kernels::select_kernel_set();
  const ImageF mosaic = test::uniform_random_mosaic(96, 70, 7);
  const MosaicPhase phase{1, 0};
  for (const std::string &method : classical_methods()) {
    auto made = make_demosaicer(settings_for(method), kernels);
    ASSERT_TRUE(made.ok()) << method << ": " << made.message();
    PolarPlanes via_factory;
    ASSERT_TRUE((*made)->run(mosaic, phase, via_factory).ok()) << method;

    auto direct = make_classical_demosaicer(method, kernels);
    ASSERT_TRUE(direct.ok()) << method;
    PolarPlanes expected;
    ASSERT_TRUE((*direct)->demosaic(mosaic, phase, expected).ok()) << method;
    expect_same_planes(via_factory, expected, method);

    const DemosaicDescription &d = (*made)->description();
    EXPECT_EQ(d.method, method);
    EXPECT_EQ(d.model_name, "");
    EXPECT_EQ(d.kernel_tier, kernels.tier_name());
    EXPECT_EQ(d.threads, 2);
  }
}

TEST(DemosaicFactory, RunsOnThePoolItIsGiven) {
  auto pool = std::make_shared<ThreadPool>(3);
  auto made = make_demosaicer(settings_for("bilinear", 1), kernels::select_kernel_set(), pool);
  ASSERT_TRUE(made.ok()) << made.message();
  EXPECT_EQ(&(*made)->pool(), pool.get());
  EXPECT_EQ((*made)->description().threads, 3); // the pool's size, not settings.threads
}

TEST(DemosaicFactory, FramesCompleteInSubmissionOrderAndARefusedFrameKeepsItsPlace) {
  for (const std::string method : {"bicubic", "pfadn"}) {
    SCOPED_TRACE(method);
    auto made = make_demosaicer(settings_for(method, 3), kernels::select_kernel_set());
    ASSERT_TRUE(made.ok()) << made.message();
    constexpr int kFrames = 9;
    constexpr int kRefused = 4; // odd width: not whole 2x2 cells
    std::vector<ImageF> mosaics;
    for (int i = 0; i < kFrames; ++i)
      mosaics.push_back(test::uniform_random_mosaic(i == kRefused ? 33 : 32 + 8 * (i % 3), 24, unsigned(i)));
    std::vector<PolarPlanes> out(kFrames);
    std::mutex mutex;
    std::vector<int> order;
    std::vector<Status> results(kFrames);
    for (int i = 0; i < kFrames; ++i)
      (*made)->submit(mosaics[std::size_t(i)], MosaicPhase{}, out[std::size_t(i)], [&, i](Status s) {
        std::lock_guard lock(mutex);
        order.push_back(i);
        results[std::size_t(i)] = std::move(s);
      });
    (*made)->pool().wait_idle();
    ASSERT_EQ(order.size(), std::size_t(kFrames));
    for (int i = 0; i < kFrames; ++i) {
      EXPECT_EQ(order[std::size_t(i)], i);
      EXPECT_EQ(results[std::size_t(i)].ok(), i != kRefused) << "frame " << i << ": " << results[std::size_t(i)].message();
    }
    EXPECT_NE(results[kRefused].message().find("33x24"), std::string::npos) << results[kRefused].message();
  }
}

TEST(DemosaicFactory, PfadnRunsTheEngineOfTheGivenModelFile) {
  const std::string path = default_model_path();
  if (!std::filesystem::exists(path))
    GTEST_SKIP() << "no default model at " << path;
  const kernels::KernelSet kernels = kernels::select_kernel_set();
  DemosaicSettings s = settings_for("pfadn");
  s.model = path;
  s.tile = 32;
  auto made = make_demosaicer(s, kernels);
  ASSERT_TRUE(made.ok()) << made.message();
  const ImageF mosaic = test::uniform_random_mosaic(80, 64, 3);
  PolarPlanes via_factory;
  ASSERT_TRUE((*made)->run(mosaic, MosaicPhase{}, via_factory).ok());

  pfadn::EngineOptions options;
  options.threads = 1;
  options.tile_width = options.tile_height = 32;
  options.kernels = kernels;
  auto direct = make_pfadn_demosaicer(path, options);
  ASSERT_TRUE(direct.ok()) << direct.message();
  PolarPlanes expected;
  ASSERT_TRUE((*direct)->run(mosaic, MosaicPhase{}, expected).ok());
  expect_same_planes(via_factory, expected, "pfadn");

  const DemosaicDescription &d = (*made)->description();
  EXPECT_EQ(d.method, "pfadn");
  auto model = pfadn::load_model_file(path);
  ASSERT_TRUE(model.ok());
  EXPECT_EQ(d.model_name, model->name);
  EXPECT_EQ(d.kernel_tier, kernels.tier_name());
}

TEST(DemosaicFactory, BadSettingsAreRefusedWithTheirName) {
  const kernels::KernelSet kernels = kernels::select_kernel_set();
  auto unknown = make_demosaicer(settings_for("bilinaer"), kernels);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("'bilinaer'"), std::string::npos) << unknown.message();
  EXPECT_NE(unknown.message().find(demosaic_method_list()), std::string::npos) << unknown.message();

  DemosaicSettings missing = settings_for("pfadn");
  missing.model = "/nonexistent/model.pfadn";
  auto no_model = make_demosaicer(missing, kernels);
  ASSERT_FALSE(no_model.ok());
  EXPECT_NE(no_model.message().find("/nonexistent/model.pfadn"), std::string::npos) << no_model.message();

  DemosaicSettings bad_tile = settings_for("pfadn");
  bad_tile.tile = 7;
  if (std::filesystem::exists(default_model_path())) {
    auto refused = make_demosaicer(bad_tile, kernels);
    ASSERT_FALSE(refused.ok());
    EXPECT_NE(refused.message().find("tile"), std::string::npos) << refused.message();
  }

  auto no_kernels = make_demosaicer(settings_for("bilinear"), kernels::KernelSet{});
  ASSERT_FALSE(no_kernels.ok());
  EXPECT_NE(no_kernels.message().find("kernel"), std::string::npos) << no_kernels.message();
}

TEST(DemosaicFactory, MethodListStartsWithPfadnThenTheClassicalOnes) {
  const std::vector<std::string> methods = demosaic_methods();
  ASSERT_FALSE(methods.empty());
  EXPECT_EQ(methods.front(), "pfadn");
  EXPECT_EQ(std::vector<std::string>(methods.begin() + 1, methods.end()), classical_methods());
  EXPECT_EQ(demosaic_method_list(), "pfadn, superpixel, bilinear, bicubic, ic");
}

} // namespace
} // namespace polar
