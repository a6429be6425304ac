// Times the PFADN engine on a full IMX250MZR frame (2448x2048, synthetic mosaic) for
// every kernel tier this CPU runs and 1 and 2 threads, prints the per-layer time of the
// best tier, and runs the same network on the same frame through OpenCV DNN 4.6 (built
// layer by layer with the cv::dnn::Net API) and, when Debian's python3-torch is
// importable by /usr/bin/python3, through PyTorch (bench/pfadn_torch.py, the network of
// training/pfadn_torch.py), with ratios.
//
//   polar-pfadn-bench [--model FILE] [--runs N] [--width W --height H] [--tile T|WxH]
//                     [--threads 1,2] [--tiers avx512,avx512-bf16,avx2,generic] [--reference]
//                     [--baseline-runs N] [--torch-runs N] [--no-opencv] [--no-torch]
//                     [--torch-script PATH]
//
// Without --model the authors' camera model is imported from
// $POLAR_SHARED_DIR/models/PFADN_camera_model_14_11.h5 (default: ../shared beside the
// source tree, as configured).
// GFLOP/s count 2 flops per multiply-accumulate of the network (network.h,
// macs_per_pixel()) per frame; the per-layer table counts the MACs each kernel call
// really did (tile halos included).
//
// The sections: options.h (command line), inputs.h (model, frame), timing.h (clocks,
// whole frames), fma_peak.h, layer_profile.h (per layer), opencv_dnn.h, torch_baseline.h.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "demosaic/pfadn/engine.h"
#include "demosaic/pfadn/network.h"
#include "fma_peak.h"
#include "inputs.h"
#include "kernels/kernel_set.h"
#include "kernels/reference/pfadn_layers.h"
#include "layer_profile.h"
#include "options.h"
#include "timing.h"
#include "torch_baseline.h"
#ifdef POLAR_BENCH_OPENCV_DNN
#include "opencv_dnn.h"
#endif

using namespace polar;
using namespace polar::pfadn;
using namespace pfadn_bench;

int main(int argc, char **argv) {
  const Options o = parse(argc, argv);
  std::string origin;
  const std::optional<Model> model = load_model(o, origin);
  if (!model) {
    std::printf("polar-pfadn-bench: skipped: no model (pass --model FILE, or provide "
                "$POLAR_SHARED_DIR/models/PFADN_camera_model_14_11.h5)\n");
    return 0;
  }
  const ImageF mosaic = synthetic_mosaic(o.width, o.height, 2448);
  const double peak512 = fma_peak_gflops(kernels::CpuTier::Avx512), peak256 = fma_peak_gflops(kernels::CpuTier::Avx2);
  const double pixels = double(o.width) * o.height;
  const double gflop = macs_per_pixel() * 2.0 * pixels / 1e9;
  std::printf("PFADN on a %dx%d synthetic mosaic, model %s\n", o.width, o.height, origin.c_str());
  std::printf("network: %.0f MAC/pixel, %.1f GFLOP/frame; tiles %dx%d; CPU tier detected: %s; median of %d runs\n\n",
              macs_per_pixel(), gflop, o.tile, o.tile_height, std::string(kernels::tier_name(kernels::detected_tier())).c_str(),
              o.runs);
  std::printf("register-only FMA peak of one core (thread CPU time): avx512 %.1f GFLOP/s, avx2 %.1f GFLOP/s\n",
              peak512, peak256);
  std::printf("times: wall clock (median, min) and process CPU time; the machine may be shared\n\n");

  // The tiers to time, best first.
  std::vector<const kernels::PfadnLayerKernels *> tiers;
  std::vector<std::string> wanted = o.tiers;
  if (wanted.empty())
    wanted = {"avx512", "avx512-bf16", "avx2", "generic"};
  for (const std::string &name : wanted) {
    // "<tier>-bf16": that tier's set in bf16 (kernels/kernel_set.h, with_precision).
    const bool bf16 = name.size() > 5 && name.compare(name.size() - 5, 5, "-bf16") == 0;
    const auto t = kernels::parse_tier(bf16 ? name.substr(0, name.size() - 5) : name);
    if (!t) {
      std::fprintf(stderr, "polar-pfadn-bench: unknown tier '%s' (avx512, avx512-bf16, avx2, generic)\n",
                   name.c_str());
      return 2;
    }
    const std::optional<kernels::KernelSet> set = kernels::kernel_set_for(*t);
    if (!set) {
      std::printf("tier %-9s skipped: %s\n", name.c_str(),
                  kernels::tier_supported(*t) ? "not compiled" : "not supported by this CPU");
      continue;
    }
    if (bf16) {
      const auto in_bf16 = kernels::with_precision(*set, kernels::Precision::Bf16);
      if (!in_bf16.ok()) {
        std::printf("tier %-9s skipped: %s\n", name.c_str(), in_bf16.message().c_str());
        continue;
      }
      tiers.push_back(in_bf16->pfadn_layers);
      continue;
    }
    tiers.push_back(set->pfadn_layers);
  }
  if (o.reference)
    tiers.push_back(&kernels::pfadn_layers_reference());

  PolarPlanes planes;
  RawOutputs best_raw;
  std::vector<std::pair<int, EngineTiming>> best_ms; // (threads, timing) of the best tier
  std::printf("%-12s %7s %11s %11s %9s %13s\n", "tier", "threads", "ms/frame", "min ms", "GFLOP/s", "CPU ms/frame");
  for (std::size_t i = 0; i < tiers.size(); ++i)
    for (int threads : o.threads) {
      auto engine = make_engine(*model, *tiers[i], threads, o.tile, o.tile_height);
      RawOutputs raw;
      const bool slow = tiers[i] == &kernels::pfadn_layers_reference();
      const EngineTiming t = time_engine(*engine, mosaic, slow ? 1 : o.runs, planes, raw);
      std::printf("%-12s %7d %11.1f %11.1f %9.1f %13.1f\n", tiers[i]->name, threads, t.median_ms, t.min_ms,
                  gflop / (t.median_ms / 1e3), t.cpu_ms);
      std::fflush(stdout);
      if (i == 0) {
        best_ms.emplace_back(threads, t);
        if (best_raw.intensity.width() == 0)
          best_raw = std::move(raw);
      }
    }
  if (tiers.empty())
    return 0;

  // Per-layer breakdown of the best tier.
  print_layer_profile(o, *model, mosaic, *tiers[0], peak512, peak256);

  if (o.opencv) {
#ifdef POLAR_BENCH_OPENCV_DNN
    run_opencv(o, *model, mosaic, best_raw, best_ms);
#else
    std::printf("\nOpenCV DNN: skipped: this build does not link opencv_dnn (see bench/CMakeLists.txt: "
                "needs opencv_dnn and POLAR_BENCH_OPENCV_DNN=1)\n");
#endif
  }
  if (o.torch)
    run_torch(o, *model, mosaic, best_raw, best_ms);
  return 0;
}
