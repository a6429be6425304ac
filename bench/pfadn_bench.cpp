// Times the PFADN engine on a full IMX250MZR frame (2448x2048, synthetic mosaic) for
// every kernel tier this CPU runs and 1 and 2 threads, prints the per-layer time of the
// best tier, and runs the same network on the same frame through OpenCV DNN 4.6 (built
// layer by layer with the cv::dnn::Net API) and, when Debian's python3-torch is
// importable by /usr/bin/python3, through PyTorch (bench/pfadn_torch.py), with ratios.
//
//   polar-pfadn-bench [--model FILE] [--runs N] [--width W --height H] [--tile T]
//                     [--threads 1,2] [--tiers avx512,avx2,generic] [--reference]
//                     [--baseline-runs N] [--torch-runs N] [--no-opencv] [--no-torch]
//                     [--torch-script PATH]
//
// Without --model the authors' camera model is imported from
// $POLAR_SHARED_DIR/models/PFADN_camera_model_14_11.h5 (default: ../shared beside the source tree, as configured).
// GFLOP/s count 2 flops per multiply-accumulate of the network (network.h,
// macs_per_pixel()) per frame; the per-layer table counts the MACs each kernel call
// really did (tile halos included).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

// GCC 12's _mm512_undefined_ps() trips -Wuninitialized where it is inlined (GCC bug
// 105593); the header alone is exempted.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#include <unistd.h>

#include "core/image.h"
#include "demosaic/pfadn/engine.h"
#include "demosaic/pfadn/keras_import.h"
#include "demosaic/pfadn/kernels.h"
#include "demosaic/pfadn/model.h"
#include "demosaic/pfadn/model_file.h"
#include "demosaic/pfadn/network.h"
#include "demosaic/pfadn/reference_engine.h"
#include "kernels/cpu_tier.h"
#include "kernels/pfadn_layers.h"

#ifdef POLAR_BENCH_OPENCV_DNN
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#endif

namespace {

using namespace polar;
using namespace polar::pfadn;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string model_path;
  int runs = 5;
  int baseline_runs = 3; // OpenCV DNN takes seconds per frame
  int torch_runs = 1;    // PyTorch tens of seconds
  int width = 2448;
  int height = 2048;
  int tile = 128;
  std::vector<int> threads{1, 2};
  std::vector<std::string> tiers; // empty: every compiled tier this CPU supports
  bool reference = false;
  bool opencv = true;
  bool torch = true;
  std::string torch_script;
};

[[noreturn]] void usage(const char *problem) {
  std::fprintf(stderr,
               "polar-pfadn-bench: %s\n"
               "usage: polar-pfadn-bench [--model FILE] [--runs N] [--width W --height H] [--tile T]\n"
               "                         [--threads 1,2] [--tiers avx512,avx2,generic] [--reference]\n"
               "                         [--baseline-runs N] [--torch-runs N] [--no-opencv] [--no-torch]\n"
               "                         [--torch-script PATH]\n",
               problem);
  std::exit(2);
}

int parse_int(const char *flag, const char *text, int lo, int hi) {
  char *end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (!end || *end || v < lo || v > hi)
    usage((std::string(flag) + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got '" + text + "'")
              .c_str());
  return int(v);
}

std::vector<std::string> split_list(const std::string &s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty())
      out.push_back(item);
  return out;
}

Options parse(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char * {
      if (i + 1 >= argc)
        usage((a + " needs a value").c_str());
      return argv[++i];
    };
    if (a == "--model") o.model_path = value();
    else if (a == "--runs") o.runs = parse_int("--runs", value(), 1, 1000);
    else if (a == "--baseline-runs") o.baseline_runs = parse_int("--baseline-runs", value(), 1, 100);
    else if (a == "--torch-runs") o.torch_runs = parse_int("--torch-runs", value(), 1, 100);
    else if (a == "--width") o.width = parse_int("--width", value(), 64, 16384);
    else if (a == "--height") o.height = parse_int("--height", value(), 64, 16384);
    else if (a == "--tile") o.tile = parse_int("--tile", value(), 8, 8192);
    else if (a == "--threads") {
      o.threads.clear();
      for (const std::string &t : split_list(value()))
        o.threads.push_back(parse_int("--threads", t.c_str(), 1, 256));
    } else if (a == "--tiers") o.tiers = split_list(value());
    else if (a == "--reference") o.reference = true;
    else if (a == "--no-opencv") o.opencv = false;
    else if (a == "--no-torch") o.torch = false;
    else if (a == "--torch-script") o.torch_script = value();
    else usage(("unknown argument '" + a + "'").c_str());
  }
  if (o.width % 2 || o.height % 2)
    usage("--width and --height must be even");
  if (o.tile % 2)
    usage("--tile must be even");
  return o;
}

std::optional<Model> load_model(const Options &o, std::string &origin) {
  if (!o.model_path.empty()) {
    auto m = load_model_file(o.model_path);
    if (!m) {
      std::fprintf(stderr, "polar-pfadn-bench: %s\n", m.message().c_str());
      std::exit(1);
    }
    origin = o.model_path;
    return std::move(*m);
  }
  const char *shared = std::getenv("POLAR_SHARED_DIR");
  const std::filesystem::path h5 =
      std::filesystem::path(shared && *shared ? shared : POLAR_SHARED_DIR) / "models" / "PFADN_camera_model_14_11.h5";
  if (!std::filesystem::exists(h5))
    return std::nullopt;
  auto m = import_keras_h5(h5.string());
  if (!m) {
    std::fprintf(stderr, "polar-pfadn-bench: importing %s: %s\n", h5.c_str(), m.message().c_str());
    std::exit(1);
  }
  origin = h5.string() + " (Keras import)";
  return std::move(*m);
}

// A mosaic with structure at every scale (gradients, edges, texture, noise) in [0, 1].
ImageF synthetic_mosaic(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float f1 = 0.004f + 0.004f * u(rng), f2 = 0.03f + 0.02f * u(rng), phase = 6.28f * u(rng);
  ImageF m(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float smooth = 0.45f + 0.25f * std::sin(f1 * float(x) + phase) * std::cos(f1 * float(y));
      const float texture = 0.1f * std::sin(f2 * float(x + 2 * y));
      const float edge = ((x / 97 + y / 61) % 2) ? 0.15f : 0.0f;
      const float filter = 0.05f * float((x & 1) + 2 * (y & 1)); // a polarised signal
      m.at(x, y) = std::clamp(smooth + texture + edge + filter + 0.02f * (u(rng) - 0.5f), 0.0f, 1.0f);
    }
  return m;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Wall and process CPU milliseconds of each run.
struct Runs {
  std::vector<double> wall_ms, cpu_ms;
};
Runs time_runs(int runs, const std::function<void()> &work);


// ---------------------------------------------------------------------------------
// Register-only FMA peak of one core (16 independent accumulators, no loads), in thread
// CPU time: the yardstick of the per-layer GFLOP/s. Compiled for the ISA by attribute
// and only called where the CPU has it.

__attribute__((target("avx512f,fma"), noinline)) float fma_loop_avx512(long iterations) {
  __m512 acc[16];
  for (int i = 0; i < 16; ++i)
    acc[i] = _mm512_set1_ps(1.0f + 1e-3f * float(i));
  const __m512 a = _mm512_set1_ps(0.999999f), b = _mm512_set1_ps(1e-7f);
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < 16; ++i)
      acc[i] = _mm512_fmadd_ps(acc[i], a, b);
  __m512 s = acc[0];
  for (int i = 1; i < 16; ++i)
    s = _mm512_add_ps(s, acc[i]);
  return _mm512_reduce_add_ps(s);
}

__attribute__((target("avx2,fma"), noinline)) float fma_loop_avx2(long iterations) {
  __m256 acc[16];
  for (int i = 0; i < 16; ++i)
    acc[i] = _mm256_set1_ps(1.0f + 1e-3f * float(i));
  const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < 16; ++i)
      acc[i] = _mm256_fmadd_ps(acc[i], a, b);
  float out[8];
  _mm256_storeu_ps(out, acc[0]);
  return out[0];
}

double thread_seconds();

// GFLOP/s of the best of a few runs; 0 where the CPU lacks the ISA.
double fma_peak_gflops(kernels::CpuTier tier) {
  if (!kernels::tier_supported(tier) || tier == kernels::CpuTier::Generic)
    return 0.0;
  const long iterations = 20000000;
  const int lanes = tier == kernels::CpuTier::Avx512 ? 16 : 8;
  double best = 0;
  for (int r = 0; r < 5; ++r) {
    const double t0 = thread_seconds();
    volatile float sink = tier == kernels::CpuTier::Avx512 ? fma_loop_avx512(iterations) : fma_loop_avx2(iterations);
    (void)sink;
    best = std::max(best, 2.0 * lanes * 16 * double(iterations) / (thread_seconds() - t0) / 1e9);
  }
  return best;
}

// ---------------------------------------------------------------------------------
// Per-layer timing: a kernel table that forwards to a tier and clocks every call,
// keyed by the layer's shape (the 3x3 12->12 slot holds the five layers of that shape).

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
const Kernels *g_profiled = nullptr;

// Kernel calls are clocked in thread CPU time: on a shared machine wall time would
// also count the time the thread waited for a core.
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

void profiled_conv2d(const Conv2dArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->conv2d(a);
  const ConvWeights &w = *a.weights;
  g_profile.record(1000000 + w.kh * 100000 + w.cin * 100 + w.cout, w.kh == 5 ? "heads conv" : "conv", w.kh, w.cin,
                   w.cout, seconds_since(t0), double(a.out.width) * a.out.height * w.kh * w.kw * w.cin * w.cout);
}
void profiled_mosaic(const MosaicConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->mosaic_conv(a);
  const ConvWeights &w = *a.weights[0];
  g_profile.record(2000000 + w.cin * 100 + w.cout, "mosaic conv", 2, w.cin, w.cout, seconds_since(t0),
                   double(a.width) * a.height * 4 * w.cin * w.cout);
}
void profiled_transposed(const TransposedConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->transposed_conv(a);
  g_profile.record(3000000, "transposed conv", 5, a.in.channels, 1, seconds_since(t0),
                   double(a.out.width) * a.out.height / 4 * 25 * a.in.channels);
}
void profiled_upsample(const UpsampleArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->upsample_bilinear(a);
  g_profile.record(4000000, "bilinear x2", 0, a.in.channels, 0, seconds_since(t0), 0.0);
}
const Kernels kProfiledKernels{"profiled", profiled_conv2d, profiled_mosaic, profiled_transposed, profiled_upsample};

// ---------------------------------------------------------------------------------

struct EngineTiming {
  double median_ms = 0;
  double min_ms = 0;
  double cpu_ms = 0; // median process CPU time per frame, all threads
};

std::unique_ptr<Engine> make_engine(const Model &model, const Kernels &kernels, int threads, int tile) {
  EngineOptions o;
  o.threads = threads;
  o.tile_width = o.tile_height = tile;
  o.kernels = &kernels;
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

// Largest |a - b| over the interior (away from the border effects of both graphs).
struct Agreement {
  double max_abs = 0;
  double scale = 0; // max |reference| there
};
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

#ifdef POLAR_BENCH_OPENCV_DNN
const Tensor &tensor_of(const Model &m, const std::string &name) {
  const Tensor *t = m.find(name);
  if (!t) {
    std::fprintf(stderr, "polar-pfadn-bench: the model has no tensor %s\n", name.c_str());
    std::exit(1);
  }
  return *t;
}

// ---------------------------------------------------------------------------------
// The same network as a cv::dnn graph (NCHW). Mosaiced convs: per parity a crop, a 2x2
// stride-2 conv, zero padding of the missing last cell row/column (the interior does not
// see it), channel concat; block 0 goes back to full resolution by depth-to-space
// (reshape, permute, reshape). The 5x5 stride-2 transposed conv is written as a 3x3 conv
// 64 -> 4 plus depth-to-space (OpenCV 4.6 crashes in its deconvolution at this size):
// output pixel 2m + a sums input cells m - 1 + d (d = 0..2) with tap k = 3 + a - 2 d,
// which is exactly the transposed conv (kernels.h) in the interior.

class CvGraph {
public:
  cv::dnn::Net net;

  // Adds a layer fed by (from, output 0) and returns its id.
  int add(const std::string &type, cv::dnn::LayerParams p, std::vector<int> from) {
    p.type = type;
    p.name = type + "_" + std::to_string(counter_++);
    const int id = net.addLayer(p.name, type, p);
    for (std::size_t i = 0; i < from.size(); ++i)
      net.connect(from[i], 0, id, int(i));
    names_[id] = p.name;
    return id;
  }
  const std::string &name(int id) { return names_[id]; }

  int conv(int from, const Model &m, const LayerSpec &l, int stride, int pad) {
    const Tensor &k = tensor_of(m, kernel_name(l));
    const Tensor &b = tensor_of(m, bias_name(l));
    const int kh = l.kernel, cin = l.in_channels, cout = l.out_channels;
    cv::Mat weights({cout, cin, kh, kh}, CV_32F);
    for (int ky = 0; ky < kh; ++ky)
      for (int kx = 0; kx < kh; ++kx)
        for (int ci = 0; ci < cin; ++ci)
          for (int co = 0; co < cout; ++co)
            weights.ptr<float>()[((std::size_t(co) * cin + ci) * kh + ky) * kh + kx] =
                k.data[((std::size_t(ky) * kh + kx) * cin + ci) * cout + co];
    cv::Mat bias(cout, 1, CV_32F);
    std::copy(b.data.begin(), b.data.end(), bias.ptr<float>());
    return conv_layer(from, weights, bias, kh, stride, pad, l.relu);
  }

  int conv_layer(int from, const cv::Mat &weights, const cv::Mat &bias, int kernel, int stride, int pad, bool relu) {
    cv::dnn::LayerParams p;
    p.set("kernel_size", kernel);
    p.set("stride", stride);
    p.set("pad", pad);
    p.set("num_output", weights.size[0]);
    p.set("bias_term", true);
    p.blobs = {weights, bias};
    const int id = add("Convolution", p, {from});
    return relu ? add("ReLU", {}, {id}) : id;
  }

  int slice(int from, int r, int c) {
    cv::dnn::LayerParams p;
    const int begin[4] = {0, 0, r, c}, size[4] = {-1, -1, -1, -1};
    p.set("begin", cv::dnn::DictValue::arrayInt(begin, 4));
    p.set("size", cv::dnn::DictValue::arrayInt(size, 4));
    return add("Slice", p, {from});
  }

  int pad_end(int from, int rows, int cols) {
    if (!rows && !cols)
      return from;
    cv::dnn::LayerParams p;
    const int pads[8] = {0, 0, 0, 0, 0, rows, 0, cols};
    p.set("paddings", cv::dnn::DictValue::arrayInt(pads, 8));
    return add("Padding", p, {from});
  }

  int concat(const std::vector<int> &from) {
    cv::dnn::LayerParams p;
    p.set("axis", 1);
    return add("Concat", p, from);
  }

  // [1, 4 C, h, w] with channel (2 a_y + a_x) C + k -> [1, C, 2h, 2w].
  int depth_to_space(int from, int channels, int h, int w) {
    cv::dnn::LayerParams r1, perm, r2;
    const int d1[6] = {1, 2, 2, channels, h, w};
    r1.set("dim", cv::dnn::DictValue::arrayInt(d1, 6));
    const int order[6] = {0, 3, 4, 1, 5, 2};
    perm.set("order", cv::dnn::DictValue::arrayInt(order, 6));
    const int d2[4] = {1, channels, 2 * h, 2 * w};
    r2.set("dim", cv::dnn::DictValue::arrayInt(d2, 4));
    return add("Reshape", r2, {add("Permute", perm, {add("Reshape", r1, {from})})});
  }

  // One mosaiced-conv block; parity order (r, c) by `order`.
  int mosaic_block(int from, const Model &m, int block, const std::vector<std::pair<int, int>> &order) {
    std::vector<int> parts;
    for (auto [r, c] : order) {
      const LayerSpec &l = layer(mosaic_conv_layer(block, r, c));
      LayerSpec linear = l;
      linear.relu = false;
      parts.push_back(pad_end(conv(slice(from, r, c), m, linear, 2, 0), r, c));
    }
    return add("ReLU", {}, {concat(parts)});
  }

  // The transposed conv as a 3x3 conv to the four output parities.
  int transposed_as_conv(int from, const Model &m) {
    const LayerSpec &l = layer(kIntDeconv);
    const Tensor &k = tensor_of(m, kernel_name(l));
    const Tensor &b = tensor_of(m, bias_name(l));
    const int cin = l.in_channels;
    cv::Mat weights({4, cin, 3, 3}, CV_32F, cv::Scalar(0));
    for (int ay = 0; ay < 2; ++ay)
      for (int ax = 0; ax < 2; ++ax)
        for (int dy = 0; dy < 3; ++dy)
          for (int dx = 0; dx < 3; ++dx) {
            const int ky = 3 + ay - 2 * dy, kx = 3 + ax - 2 * dx;
            if (ky < 0 || ky >= 5 || kx < 0 || kx >= 5)
              continue;
            for (int ci = 0; ci < cin; ++ci)
              weights.ptr<float>()[((std::size_t(2 * ay + ax) * cin + ci) * 3 + dy) * 3 + dx] =
                  k.data[(std::size_t(ky) * 5 + kx) * cin + ci];
          }
    cv::Mat bias(4, 1, CV_32F, cv::Scalar(b.data[0]));
    return conv_layer(from, weights, bias, 3, 1, 1, false);
  }

private:
  int counter_ = 0;
  std::map<int, std::string> names_;
};

struct CvNetwork {
  CvGraph g;
  std::string intensity, heads;
};

CvNetwork build_opencv_network(const Model &m, int width, int height) {
  CvNetwork n;
  CvGraph &g = n.g;
  g.net.setInputsNames({"mosaic"});
  const int h = height / 2, w = width / 2;
  // Block 0 at full resolution (depth-to-space order (r, c) = 2 r + c), block 1 in the
  // stacking order of the cube: t[::2,::2], t[1::2,::2], t[::2,1::2], t[1::2,1::2].
  const int b0 = g.depth_to_space(g.mosaic_block(0, m, 0, {{0, 0}, {0, 1}, {1, 0}, {1, 1}}), kFeatureChannels, h, w);
  const int cube = g.mosaic_block(b0, m, 1, {{0, 0}, {1, 0}, {0, 1}, {1, 1}});
  int t = g.conv(cube, m, layer(kIntShrink), 1, 0);
  for (LayerIndex i : {kIntMap1, kIntMap2, kIntMap3, kIntMap4})
    t = g.conv(t, m, layer(i), 1, 1);
  t = g.conv(t, m, layer(kIntExpand), 1, 0);
  const int intensity = g.depth_to_space(g.transposed_as_conv(t, m), 1, h, w);
  int a = g.conv(cube, m, layer(kAngReduce), 1, 0);
  a = g.conv(a, m, layer(kAngConv1), 1, 1);
  a = g.conv(a, m, layer(kAngConv2), 1, 1);
  cv::dnn::LayerParams up;
  up.set("interpolation", "bilinear");
  up.set("zoom_factor", 2);
  up.set("align_corners", false);
  up.set("half_pixel_centers", true);
  a = g.add("Resize", up, {a});
  const int hu = g.conv(a, m, layer(kAngHeadU), 1, 2);
  const int hv = g.conv(a, m, layer(kAngHeadV), 1, 2);
  const int heads = g.concat({hu, hv});
  n.intensity = g.name(intensity);
  n.heads = g.name(heads);
  return n;
}

void run_opencv(const Options &o, const Model &model, const ImageF &mosaic, const RawOutputs &ours,
                const std::vector<std::pair<int, EngineTiming>> &our_ms) {
  std::printf("\nOpenCV DNN %s on the same frame (cv::dnn::Net built layer by layer; transposed conv as\n"
              "3x3 conv 64->4 + depth-to-space), median of %d runs:\n",
              CV_VERSION, o.baseline_runs);
  const int w = mosaic.width(), h = mosaic.height();
  CvNetwork n = build_opencv_network(model, w, h);
  n.g.net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  n.g.net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  cv::Mat blob({1, 1, h, w}, CV_32F);
  for (int y = 0; y < h; ++y)
    std::copy(mosaic.row(y), mosaic.row(y) + w, blob.ptr<float>() + std::size_t(y) * w);
  std::vector<cv::Mat> outs;
  for (int threads : o.threads) {
    cv::setNumThreads(threads);
    n.g.net.setInput(blob);
    n.g.net.forward(outs, std::vector<cv::String>{n.intensity, n.heads}); // warm-up
    const Runs r = time_runs(o.baseline_runs, [&] {
      n.g.net.setInput(blob);
      n.g.net.forward(outs, std::vector<cv::String>{n.intensity, n.heads});
    });
    const EngineTiming *ours = nullptr;
    for (const auto &[t, timing] : our_ms)
      if (t == threads)
        ours = &timing;
    const double ms = median(r.wall_ms), cpu = median(r.cpu_ms);
    std::printf("  %d thread%s: %9.1f ms/frame  %6.1f GFLOP/s  CPU %9.1f ms/frame", threads, threads > 1 ? "s" : " ",
                ms, macs_per_pixel() * 2.0 * w * h / (ms * 1e6), cpu);
    if (ours)
      std::printf("  -> PFADN engine is %.1fx faster (%.1fx in CPU time)", ms / ours->median_ms, cpu / ours->cpu_ms);
    std::printf("\n");
  }
  // Agreement in the interior (both graphs treat the image border their own way).
  const cv::Mat &ci = outs[0], &cuv = outs[1];
  std::vector<float> intensity(std::size_t(w) * h), u(intensity.size()), v(intensity.size());
  const float *pi = ci.ptr<float>(), *pu = cuv.ptr<float>(), *pv = pu + std::size_t(w) * h;
  for (std::size_t i = 0; i < intensity.size(); ++i) {
    intensity[i] = pi[i];
    const float inv = 1.0f / std::sqrt(std::max(pu[i] * pu[i] + pv[i] * pv[i], 1e-12f));
    u[i] = pu[i] * inv;
    v[i] = pv[i] * inv;
  }
  const int margin = 32;
  const Agreement ai = compare_interior(ours.intensity, intensity, margin);
  const Agreement au = compare_interior(ours.u, u, margin), av = compare_interior(ours.v, v, margin);
  std::printf("  agreement with the engine %d px inside the border: intensity max |d| = %.2e (of max %.3f), "
              "u %.2e, v %.2e\n",
              margin, ai.max_abs, ai.scale, au.max_abs, av.max_abs);
}
#endif

// ---------------------------------------------------------------------------------
// PyTorch through bench/pfadn_torch.py: weights and mosaic go through a temporary folder.

std::string find_torch_script(const Options &o) {
  if (!o.torch_script.empty())
    return o.torch_script;
  std::vector<std::filesystem::path> candidates{"bench/pfadn_torch.py"};
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = 0;
    const auto dir = std::filesystem::path(exe).parent_path();
    candidates.push_back(dir / ".." / ".." / "bench" / "pfadn_torch.py");
    candidates.push_back(dir / ".." / "bench" / "pfadn_torch.py");
  }
  for (const auto &c : candidates)
    if (std::filesystem::exists(c))
      return std::filesystem::weakly_canonical(c).string();
  return {};
}

void write_floats(std::ofstream &f, const float *p, std::size_t n) {
  f.write(reinterpret_cast<const char *>(p), std::streamsize(n * sizeof(float)));
}

void run_torch(const Options &o, const Model &model, const ImageF &mosaic, const RawOutputs &ours,
               const std::vector<std::pair<int, EngineTiming>> &our_ms) {
  std::printf("\nPyTorch on the same frame:\n");
  if (std::system("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") != 0) {
    std::printf("  skipped: /usr/bin/python3 cannot import torch (apt-get install python3-torch)\n");
    return;
  }
  const std::string script = find_torch_script(o);
  if (script.empty()) {
    std::printf("  skipped: bench/pfadn_torch.py not found (run from the repository root or pass --torch-script)\n");
    return;
  }
  char dir_template[] = "/tmp/polar-pfadn-bench-XXXXXX";
  if (!mkdtemp(dir_template)) {
    std::printf("  skipped: cannot create a temporary folder\n");
    return;
  }
  const std::filesystem::path dir = dir_template;
  {
    // Tensors: "PFWT", count, then per tensor: name length, name, rank, dims, floats.
    std::ofstream f(dir / "weights.bin", std::ios::binary);
    const std::uint32_t magic = 0x54574650, count = std::uint32_t(model.tensors.size());
    f.write(reinterpret_cast<const char *>(&magic), 4);
    f.write(reinterpret_cast<const char *>(&count), 4);
    for (const Tensor &t : model.tensors) {
      const std::uint32_t len = std::uint32_t(t.name.size()), rank = std::uint32_t(t.shape.size());
      f.write(reinterpret_cast<const char *>(&len), 4);
      f.write(t.name.data(), len);
      f.write(reinterpret_cast<const char *>(&rank), 4);
      for (int d : t.shape) {
        const std::int32_t v = d;
        f.write(reinterpret_cast<const char *>(&v), 4);
      }
      write_floats(f, t.data.data(), t.data.size());
    }
    std::ofstream m(dir / "mosaic.bin", std::ios::binary);
    for (int y = 0; y < mosaic.height(); ++y)
      write_floats(m, mosaic.row(y), std::size_t(mosaic.width()));
  }
  const int w = mosaic.width(), h = mosaic.height();
  for (int threads : o.threads) {
    const std::string cmd = "/usr/bin/python3 '" + script + "' --dir '" + dir.string() + "' --width " +
                            std::to_string(w) + " --height " + std::to_string(h) + " --threads " +
                            std::to_string(threads) + " --runs " + std::to_string(o.torch_runs);
    FILE *p = popen(cmd.c_str(), "r");
    double ms = 0, cpu = 0;
    char line[512];
    while (p && std::fgets(line, sizeof line, p))
      if (std::sscanf(line, "ms_per_frame=%lf", &ms) != 1 && std::sscanf(line, "cpu_ms_per_frame=%lf", &cpu) != 1)
        std::printf("  [torch] %s", line);
    const int rc = p ? pclose(p) : -1;
    if (rc != 0 || ms <= 0) {
      std::printf("  %d thread%s: the script failed (exit %d)\n", threads, threads > 1 ? "s" : " ", rc);
      continue;
    }
    const EngineTiming *ours = nullptr;
    for (const auto &[t, timing] : our_ms)
      if (t == threads)
        ours = &timing;
    std::printf("  %d thread%s: %9.1f ms/frame  %6.1f GFLOP/s  CPU %9.1f ms/frame", threads, threads > 1 ? "s" : " ",
                ms, macs_per_pixel() * 2.0 * w * h / (ms * 1e6), cpu);
    if (ours)
      std::printf("  -> PFADN engine is %.1fx faster (%.1fx in CPU time)", ms / ours->median_ms, cpu / ours->cpu_ms);
    std::printf("\n");
  }
  auto read = [&](const char *name) {
    std::vector<float> v(std::size_t(w) * h, NAN);
    std::ifstream f(dir / name, std::ios::binary);
    f.read(reinterpret_cast<char *>(v.data()), std::streamsize(v.size() * sizeof(float)));
    return v;
  };
  const int margin = 32;
  const Agreement ai = compare_interior(ours.intensity, read("intensity.bin"), margin);
  const Agreement au = compare_interior(ours.u, read("u.bin"), margin);
  const Agreement av = compare_interior(ours.v, read("v.bin"), margin);
  std::printf("  agreement with the engine %d px inside the border: intensity max |d| = %.2e (of max %.3f), "
              "u %.2e, v %.2e\n",
              margin, ai.max_abs, ai.scale, au.max_abs, av.max_abs);
  std::filesystem::remove_all(dir);
}

} // namespace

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
              macs_per_pixel(), gflop, o.tile, o.tile, std::string(kernels::tier_name(kernels::detected_tier())).c_str(),
              o.runs);
  std::printf("register-only FMA peak of one core (thread CPU time): avx512 %.1f GFLOP/s, avx2 %.1f GFLOP/s\n",
              peak512, peak256);
  std::printf("times: wall clock (median, min) and process CPU time; the machine may be shared\n\n");

  // The tiers to time, best first.
  std::vector<const Kernels *> tiers;
  std::vector<std::string> wanted = o.tiers;
  if (wanted.empty())
    wanted = {"avx512", "avx2", "generic"};
  for (const std::string &name : wanted) {
    const auto t = kernels::parse_tier(name);
    if (!t) {
      std::fprintf(stderr, "polar-pfadn-bench: unknown tier '%s' (avx512, avx2, generic)\n", name.c_str());
      return 2;
    }
    const Kernels *k = kernels::pfadn_layers_for(*t);
    if (!kernels::tier_supported(*t) || !k) {
      std::printf("tier %-9s skipped: %s\n", name.c_str(), k ? "not supported by this CPU" : "not compiled");
      continue;
    }
    tiers.push_back(k);
  }
  if (o.reference)
    tiers.push_back(&reference_kernels());

  PolarPlanes planes;
  RawOutputs best_raw;
  std::vector<std::pair<int, EngineTiming>> best_ms; // (threads, timing) of the best tier
  std::printf("%-10s %7s %11s %11s %9s %13s\n", "tier", "threads", "ms/frame", "min ms", "GFLOP/s", "CPU ms/frame");
  for (std::size_t i = 0; i < tiers.size(); ++i)
    for (int threads : o.threads) {
      auto engine = make_engine(*model, *tiers[i], threads, o.tile);
      RawOutputs raw;
      const bool slow = tiers[i] == &reference_kernels();
      const EngineTiming t = time_engine(*engine, mosaic, slow ? 1 : o.runs, planes, raw);
      std::printf("%-10s %7d %11.1f %11.1f %9.1f %13.1f\n", tiers[i]->name, threads, t.median_ms, t.min_ms,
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
  g_profiled = tiers[0];
  for (int threads : o.threads) {
    g_profile.clear();
    auto engine = make_engine(*model, kProfiledKernels, threads, o.tile);
    RawOutputs raw;
    const EngineTiming t = time_engine(*engine, mosaic, o.runs, planes, raw);
    const double frames = o.runs + 1; // the warm-up frame is clocked too
    std::printf("\nper layer, tier %s, %d thread%s (thread CPU time summed over threads, per frame):\n", tiers[0]->name,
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
    const double peak = std::string(tiers[0]->name) == "avx512" ? peak512
                        : std::string(tiers[0]->name) == "avx2"   ? peak256
                                                                  : 0.0;
    std::printf("  conv layers together: %.1f GFLOP/s per thread", 2.0 * conv_macs / conv_s / 1e9);
    if (peak > 0)
      std::printf(" = %.0f%% of the FMA peak", 100.0 * 2.0 * conv_macs / conv_s / 1e9 / peak);
    std::printf(" (%.2f GMAC/frame computed, halos included)\n", conv_macs / frames / 1e9);
  }

  if (o.opencv) {
#ifdef POLAR_BENCH_OPENCV_DNN
    run_opencv(o, *model, mosaic, best_raw, best_ms);
#else
    std::printf("\nOpenCV DNN: skipped: this build does not link opencv_dnn (see bench/pfadn_bench.cpp: "
                "needs opencv_dnn and POLAR_BENCH_OPENCV_DNN=1)\n");
#endif
  }
  if (o.torch)
    run_torch(o, *model, mosaic, best_raw, best_ms);
  return 0;
}
