#include "timing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "kernels/kernel_set.h"

namespace pfadn_bench {

using namespace polar;
using namespace polar::pfadn;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double process_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double seconds_since(double t0) { return thread_seconds() - t0; }

Runs time_runs(int runs, const std::function<void()> &work) {
  Runs r;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = Clock::now();
    const double c0 = process_seconds();
    work();
    r.cpu_ms.push_back(1e3 * (process_seconds() - c0));
    r.wall_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return r;
}

std::unique_ptr<Engine> make_engine(const Model &model, const kernels::PfadnLayerKernels &layers, int threads,
                                    int tile, int tile_height) {
  EngineOptions o;
  o.threads = threads;
  o.tile_width = tile;
  o.tile_height = tile_height > 0 ? tile_height : tile;
  o.kernels = kernels::select_kernel_set();
  o.kernels.pfadn_layers = &layers;
  auto e = Engine::create(model, o);
  if (!e) {
    std::fprintf(stderr, "polar-pfadn-bench: %s\n", e.message().c_str());
    std::exit(1);
  }
  return std::move(*e);
}

EngineTiming time_engine(Engine &engine, const ImageF &mosaic, int runs, PolarPlanes &planes, RawOutputs &raw) {
  const MosaicPhase sensor{};
  if (Status s = engine.run(mosaic, sensor, planes, &raw); !s) { // warm-up: first touch of everything
    std::fprintf(stderr, "polar-pfadn-bench: %s\n", s.message().c_str());
    std::exit(1);
  }
  const Runs r = time_runs(runs, [&] { (void)engine.run(mosaic, sensor, planes, &raw); });
  return {median(r.wall_ms), *std::min_element(r.wall_ms.begin(), r.wall_ms.end()), median(r.cpu_ms)};
}

Agreement compare_interior(const ImageF &ours, const std::vector<float> &theirs, int margin) {
  Agreement a;
  const int w = ours.width(), h = ours.height();
  for (int y = margin; y < h - margin; ++y)
    for (int x = margin; x < w - margin; ++x) {
      const double r = ours.at(x, y), t = theirs[std::size_t(y) * w + x];
      a.max_abs = std::max(a.max_abs, std::isnan(t) ? INFINITY : std::abs(r - t));
      a.scale = std::max(a.scale, std::abs(r));
    }
  return a;
}

const EngineTiming *timing_for(const std::vector<std::pair<int, EngineTiming>> &ours, int threads) {
  for (const auto &[t, timing] : ours)
    if (t == threads)
      return &timing;
  return nullptr;
}

} // namespace pfadn_bench
