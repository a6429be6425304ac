#include "layer_profile.h"

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "timing.h"

namespace pfadn_bench {

using namespace polar;
using namespace polar::pfadn;

namespace {


struct LayerSlot {
  std::string name;
  int key = 0;
  double seconds = 0;
  double macs = 0;
  long calls = 0;
};

class LayerProfile {
public:
  void record(int key, const char *kind, int kh, int cin, int cout, double seconds, double macs) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (LayerSlot &s : slots_)
      if (s.key == key) {
        s.seconds += seconds;
        s.macs += macs;
        ++s.calls;
        return;
      }
    char name[96];
    if (kh > 0)
      std::snprintf(name, sizeof name, "%s %dx%d %d->%d", kind, kh, kh, cin, cout);
    else
      std::snprintf(name, sizeof name, "%s %d ch", kind, cin);
    slots_.push_back({name, key, seconds, macs, 1});
  }
  std::vector<LayerSlot> slots() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return slots_;
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    slots_.clear();
  }

private:
  mutable std::mutex mutex_;
  std::vector<LayerSlot> slots_;
};

LayerProfile g_profile;
const kernels::PfadnLayerKernels *g_profiled = nullptr;

void profiled_conv2d(const kernels::Conv2dArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->conv2d(a);
  const kernels::ConvWeights &w = *a.weights;
  g_profile.record(1000000 + w.kh * 100000 + w.cin * 100 + w.cout, w.kh == 5 ? "heads conv" : "conv", w.kh, w.cin,
                   w.cout, seconds_since(t0), double(a.out.width) * a.out.height * w.kh * w.kw * w.cin * w.cout);
}
void profiled_mosaic(const kernels::MosaicConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->mosaic_conv(a);
  const kernels::ConvWeights &w = *a.weights[0];
  g_profile.record(2000000 + w.cin * 100 + w.cout, "mosaic conv", 2, w.cin, w.cout, seconds_since(t0),
                   double(a.width) * a.height * 4 * w.cin * w.cout);
}
void profiled_transposed(const kernels::TransposedConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->transposed_conv(a);
  g_profile.record(3000000, "transposed conv", 5, a.in.channels, 1, seconds_since(t0),
                   double(a.out.width) * a.out.height / 4 * 25 * a.in.channels);
}
void profiled_upsample(const kernels::UpsampleArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->upsample_bilinear(a);
  g_profile.record(4000000, "bilinear x2", 0, a.in.channels, 0, seconds_since(t0), 0.0);
}
const kernels::PfadnLayerKernels kProfiledKernels{"profiled", profiled_conv2d, profiled_mosaic, profiled_transposed,
                                                  profiled_upsample};

// ---------------------------------------------------------------------------------

} // namespace

void print_layer_profile(const Options &o, const Model &model, const ImageF &mosaic,
                         const kernels::PfadnLayerKernels &best, double peak512, double peak256) {
  g_profiled = &best;
  PolarPlanes planes;
  for (int threads : o.threads) {
    g_profile.clear();
    auto engine = make_engine(model, kProfiledKernels, threads, o.tile);
    RawOutputs raw;
    const EngineTiming t = time_engine(*engine, mosaic, o.runs, planes, raw);
    const double frames = o.runs + 1; // the warm-up frame is clocked too
    std::printf("\nper layer, tier %s, %d thread%s (thread CPU time summed over threads, per frame):\n", best.name,
                threads, threads > 1 ? "s" : "");
    std::printf("  %-26s %6s %10s %9s %10s\n", "layer", "calls", "ms/frame", "share", "GFLOP/s");
    double kernel_s = 0, conv_s = 0, conv_macs = 0;
    for (const LayerSlot &s : g_profile.slots())
      kernel_s += s.seconds;
    for (const LayerSlot &s : g_profile.slots()) {
      std::printf("  %-26s %6ld %10.1f %8.1f%% %10.1f\n", s.name.c_str(), long(s.calls / frames),
                  s.seconds / frames * 1e3, 100.0 * s.seconds / frames * 1e3 / t.cpu_ms,
                  s.macs > 0 ? 2.0 * s.macs / s.seconds / 1e9 : 0.0);
      if (s.macs > 0) {
        conv_s += s.seconds;
        conv_macs += s.macs;
      }
    }
    const double cpu = t.cpu_ms, outside = std::max(cpu - kernel_s / frames * 1e3, 0.0);
    std::printf("  %-26s %6s %10.1f %8.1f%%   (of %.1f CPU ms per frame; wall %.1f ms)\n", "outside the kernels", "",
                outside, 100.0 * outside / cpu, cpu, t.median_ms);
    const double peak = std::string(best.name) == "avx512" ? peak512
                        : std::string(best.name) == "avx2"   ? peak256
                                                                  : 0.0;
    std::printf("  conv layers together: %.1f GFLOP/s per thread", 2.0 * conv_macs / conv_s / 1e9);
    if (peak > 0)
      std::printf(" = %.0f%% of the FMA peak", 100.0 * 2.0 * conv_macs / conv_s / 1e9 / peak);
    std::printf(" (%.2f GMAC/frame computed, halos included)\n", conv_macs / frames / 1e9);
  }
}

} // namespace pfadn_bench
