#include "opencv_dnn.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "demosaic/pfadn/network.h"

namespace pfadn_bench {

using namespace polar;
using namespace polar::pfadn;

namespace {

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
// which is exactly the transposed conv (kernels/pfadn_layers.h) in the interior.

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

} // namespace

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
    const EngineTiming *ours = timing_for(our_ms, threads);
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

} // namespace pfadn_bench
