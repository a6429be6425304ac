// Accuracy of every classical method on the synthetic scenes, against ground truth, as
// the paper's Table I reports it. The bounds sit a margin above what each method reaches,
// so a broken method (wrong phase, swapped channels, blurred or shifted planes) fails.
#include <cstdio>
#include <gtest/gtest.h>
#include <map>
#include <string>

#include "core/quality_metrics.h"
#include "demosaic/demosaicer.h"
#include "kernels/kernel_set.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace polar {
namespace {

struct Bound {
  double min_s0_psnr_db;
  double max_aolp_mae_deg; // DoLP-masked
};

struct Case {
  std::string scene;
  bool noise;
  std::map<std::string, Bound> bounds;
};

Result<QualityReport> run(const std::string &scene_name, bool noise, const std::string &method, int offset_x,
                          int offset_y) {
  auto scene = scene::make_scene({.name = scene_name, .seed = 11, .sensor_width = 520, .sensor_height = 392});
  if (!scene.ok())
    return scene.status();
  scene::Exposure exposure;
  if (noise)
    exposure.noise = scene::NoiseModel{};
  // An odd offset puts the region in another mosaic phase; every phase must score the same.
  const scene::SensorRegion region{offset_x, offset_y, 512, 384};
  ImageF mosaic;
  scene::Truth truth;
  if (auto s = scene::render_frame(**scene, 3, region, exposure, mosaic, &truth); !s.ok())
    return s;
  auto demosaicer = make_classical_demosaicer(method, kernels::select_kernel_set());
  if (!demosaicer.ok())
    return demosaicer.status();
  PolarPlanes planes;
  if (auto s = (*demosaicer)->demosaic(mosaic, region.phase(), planes); !s.ok())
    return s;
  QualityOptions options;
  options.border = 6;
  options.dolp_mask_threshold = 0.05;
  return measure_quality(planes.s0, planes.aolp, planes.dolp, truth.s0, truth.aolp, truth.dolp, options);
}

TEST(DemosaicAccuracy, ClassicalMethodsOnSyntheticScenes) {
  // Bounds: measured values (the printed table; same for every phase) less 1 dB of PSNR
  // and plus ~20% of AoLP error. On these scenes bilinear has the lowest AoLP error and
  // IC/bicubic/bilinear the best S0, as in the paper's Table I.
  const Case cases[] = {
      {"spheres", false, {{"superpixel", {30.0, 5.0}}, {"bilinear", {32.4, 4.7}}, {"bicubic", {32.3, 5.9}}, {"ic", {32.4, 5.7}}}},
      {"ramp", false, {{"superpixel", {59.0, 0.05}}, {"bilinear", {90.0, 0.01}}, {"bicubic", {90.0, 0.01}}, {"ic", {90.0, 0.01}}}},
      {"texture", false, {{"superpixel", {26.8, 5.8}}, {"bilinear", {28.8, 5.0}}, {"bicubic", {28.9, 6.1}}, {"ic", {29.5, 5.3}}}},
      {"spheres", true, {{"superpixel", {29.9, 6.4}}, {"bilinear", {32.4, 6.8}}, {"bicubic", {32.3, 7.9}}, {"ic", {32.4, 7.7}}}},
  };
  std::printf("\n%-10s %-6s %-11s %6s %12s %12s %10s %12s\n", "scene", "noise", "method", "phase", "S0 PSNR dB",
              "S0 MAE", "AoLP MAE°", "AoLP MAE° all");
  for (const auto &c : cases)
    for (const auto &[method, bound] : c.bounds)
      for (auto [ox, oy] : {std::pair{0, 0}, std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}}) {
        SCOPED_TRACE(c.scene + (c.noise ? " noisy " : " ") + method + " offset " + std::to_string(ox) + "," +
                     std::to_string(oy));
        auto q = run(c.scene, c.noise, method, ox, oy);
        ASSERT_TRUE(q.ok()) << q.message();
        std::printf("%-10s %-6s %-11s %3d,%-2d %12.2f %12.5f %10.3f %12.3f\n", c.scene.c_str(), c.noise ? "yes" : "no",
                    method.c_str(), ox, oy, q->s0_psnr_db, q->s0_mae, q->aolp_mae_deg_masked, q->aolp_mae_deg);
        EXPECT_GE(q->s0_psnr_db, bound.min_s0_psnr_db);
        EXPECT_LE(q->aolp_mae_deg_masked, bound.max_aolp_mae_deg);
      }
}

} // namespace
} // namespace polar
