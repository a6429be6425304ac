// The reference engine against an independent, literal whole-image transcription of the
// authors' Keras graph (crop / conv / upsample / zero-pad / duplicate / mask / sum for
// the mosaiced convs, TensorFlow's scatter-and-crop transposed conv, TF half-pixel
// bilinear), in double precision, with random weights; and the DoLP against OpenCV.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "demosaic/pfadn/engine.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar;
using namespace polar::pfadn;
using namespace pfadn_test;

struct Map { // HWC, double
  int h = 0, w = 0, c = 0;
  std::vector<double> d;
  Map() = default;
  Map(int h_, int w_, int c_) : h(h_), w(w_), c(c_), d(std::size_t(h_) * w_ * c_, 0.0) {}
  double &at(int y, int x, int k) { return d[(std::size_t(y) * w + x) * c + k]; }
  double at(int y, int x, int k) const { return d[(std::size_t(y) * w + x) * c + k]; }
};

const std::vector<float> &weights(const Model &m, LayerIndex i) { return m.find(kernel_name(layer(i)))->data; }
const std::vector<float> &biases(const Model &m, LayerIndex i) { return m.find(bias_name(layer(i)))->data; }

// Keras Conv2D, stride 1, padding 'same' (symmetric zeros for odd kernels).
Map conv_same(const Map &x, const Model &m, LayerIndex i, bool relu) {
  const LayerSpec &l = layer(i);
  const auto &k = weights(m, i);
  const auto &b = biases(m, i);
  const int K = l.kernel, pad = (K - 1) / 2, co_n = l.out_channels;
  Map out(x.h, x.w, co_n);
  for (int y = 0; y < x.h; ++y)
    for (int xx = 0; xx < x.w; ++xx)
      for (int co = 0; co < co_n; ++co) {
        double s = b[std::size_t(co)];
        for (int ky = 0; ky < K; ++ky)
          for (int kx = 0; kx < K; ++kx) {
            const int sy = y + ky - pad, sx = xx + kx - pad;
            if (sy < 0 || sy >= x.h || sx < 0 || sx >= x.w)
              continue;
            for (int ci = 0; ci < x.c; ++ci)
              s += x.at(sy, sx, ci) * k[((std::size_t(ky) * K + kx) * x.c + ci) * co_n + co];
          }
        out.at(y, xx, co) = relu ? std::max(s, 0.0) : s;
      }
  return out;
}

// The authors' block: for (r, c) crop, 2x2/2 conv + ReLU, nearest x2, zero-pad (r,r),(c,c),
// duplicate the second-to-last column/row into the last, mask to (r, c), sum.
Map mosaic_block(const Map &x, const Model &m, int block) {
  Map out(x.h, x.w, kFeatureChannels);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      const LayerIndex li = mosaic_conv_layer(block, r, c);
      const auto &k = weights(m, li);
      const auto &b = biases(m, li);
      const int qh = (x.h - r) / 2, qw = (x.w - c) / 2;
      Map q(qh, qw, kFeatureChannels);
      for (int i = 0; i < qh; ++i)
        for (int j = 0; j < qw; ++j)
          for (int co = 0; co < kFeatureChannels; ++co) {
            double s = b[std::size_t(co)];
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx)
                for (int ci = 0; ci < x.c; ++ci)
                  s += x.at(r + 2 * i + dy, c + 2 * j + dx, ci) *
                       k[((std::size_t(dy) * 2 + dx) * x.c + ci) * kFeatureChannels + co];
            q.at(i, j, co) = std::max(s, 0.0);
          }
      Map padded(x.h, x.w, kFeatureChannels); // zeros
      for (int y = 0; y < 2 * qh; ++y)
        for (int xx = 0; xx < 2 * qw; ++xx)
          for (int co = 0; co < kFeatureChannels; ++co)
            padded.at(y + r, xx + c, co) = q.at(y / 2, xx / 2, co);
      for (int co = 0; co < kFeatureChannels; ++co) {
        if (c)
          for (int y = 0; y < x.h; ++y)
            padded.at(y, x.w - 1, co) = padded.at(y, x.w - 2, co);
        if (r)
          for (int xx = 0; xx < x.w; ++xx)
            padded.at(x.h - 1, xx, co) = padded.at(x.h - 2, xx, co);
      }
      for (int y = r; y < x.h; y += 2)
        for (int xx = c; xx < x.w; xx += 2)
          for (int co = 0; co < kFeatureChannels; ++co)
            out.at(y, xx, co) += padded.at(y, xx, co);
    }
  return out;
}

struct Outputs {
  Map intensity, u, v;
};

Outputs literal_network(const ImageF &mosaic, const Model &m) {
  Map x(mosaic.height(), mosaic.width(), 1);
  for (int y = 0; y < x.h; ++y)
    for (int xx = 0; xx < x.w; ++xx)
      x.at(y, xx, 0) = mosaic.at(xx, y);
  const Map b1 = mosaic_block(mosaic_block(x, m, 0), m, 1);
  Map cube(x.h / 2, x.w / 2, kCubeChannels);
  const int order[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}}; // t[::2,::2], t[1::2,::2], t[::2,1::2], t[1::2,1::2]
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < cube.h; ++i)
      for (int j = 0; j < cube.w; ++j)
        for (int c = 0; c < kFeatureChannels; ++c)
          cube.at(i, j, k * kFeatureChannels + c) = b1.at(2 * i + order[k][0], 2 * j + order[k][1], c);

  Map a = conv_same(cube, m, kIntShrink, true);
  for (LayerIndex li : {kIntMap1, kIntMap2, kIntMap3, kIntMap4})
    a = conv_same(a, m, li, true);
  a = conv_same(a, m, kIntExpand, true);
  // TF conv2d_transpose, stride 2, 'same': scatter into the full (2n+3) output, keep [1, 2n+1).
  const auto &dk = weights(m, kIntDeconv);
  Map full(2 * a.h + 3, 2 * a.w + 3, 1);
  for (int i = 0; i < a.h; ++i)
    for (int j = 0; j < a.w; ++j)
      for (int ky = 0; ky < 5; ++ky)
        for (int kx = 0; kx < 5; ++kx)
          for (int ci = 0; ci < a.c; ++ci)
            full.at(2 * i + ky, 2 * j + kx, 0) += a.at(i, j, ci) * dk[(std::size_t(ky) * 5 + kx) * a.c + ci];
  Outputs out{Map(x.h, x.w, 1), Map(x.h, x.w, 1), Map(x.h, x.w, 1)};
  const double db = biases(m, kIntDeconv)[0];
  for (int y = 0; y < x.h; ++y)
    for (int xx = 0; xx < x.w; ++xx)
      out.intensity.at(y, xx, 0) = full.at(y + 1, xx + 1, 0) + db;

  Map g = conv_same(cube, m, kAngReduce, true);
  g = conv_same(g, m, kAngConv1, true);
  g = conv_same(g, m, kAngConv2, true);
  // tf.image.resize bilinear with half_pixel_centers.
  Map up(x.h, x.w, g.c);
  auto src = [](int o, int n, int &lo, int &hi, double &f) {
    const double in = (o + 0.5) / 2.0 - 0.5;
    const double fl = std::floor(in);
    lo = std::max(int(fl), 0);
    hi = std::min(int(std::ceil(in)), n - 1);
    f = in - fl;
  };
  for (int y = 0; y < x.h; ++y)
    for (int xx = 0; xx < x.w; ++xx) {
      int y0, y1, x0, x1;
      double fy, fx;
      src(y, g.h, y0, y1, fy);
      src(xx, g.w, x0, x1, fx);
      for (int c = 0; c < g.c; ++c) {
        const double top = g.at(y0, x0, c) + (g.at(y0, x1, c) - g.at(y0, x0, c)) * fx;
        const double bot = g.at(y1, x0, c) + (g.at(y1, x1, c) - g.at(y1, x0, c)) * fx;
        up.at(y, xx, c) = top + (bot - top) * fy;
      }
    }
  const Map u = conv_same(up, m, kAngHeadU, false), v = conv_same(up, m, kAngHeadV, false);
  for (std::size_t i = 0; i < u.d.size(); ++i) {
    const double n = std::sqrt(std::max(u.d[i] * u.d[i] + v.d[i] * v.d[i], 1e-12));
    out.u.d[i] = u.d[i] / n;
    out.v.d[i] = v.d[i] / n;
  }
  return out;
}

double max_diff(const Map &a, const ImageF &b) {
  double worst = 0;
  for (int y = 0; y < a.h; ++y)
    for (int x = 0; x < a.w; ++x)
      worst = std::max(worst, std::abs(a.at(y, x, 0) - double(b.at(x, y))));
  return worst;
}

class PfadnReference : public ::testing::TestWithParam<std::array<int, 4>> {};

TEST_P(PfadnReference, EqualsTheLiteralKerasGraph) {
  const auto [w, h, tile_w, tile_h] = GetParam();
  const Model model = random_model(21);
  const ImageF mosaic = random_mosaic(w, h, 4);
  const Outputs truth = literal_network(mosaic, model);
  EngineOptions o;
  o.threads = 2;
  o.tile_width = tile_w;
  o.tile_height = tile_h;
  o.kernels = reference_layers();
  auto engine = Engine::create(model, o);
  ASSERT_TRUE(engine.ok()) << engine.message();
  PolarPlanes planes;
  RawOutputs raw;
  ASSERT_TRUE((*engine)->run(mosaic, MosaicPhase{}, planes, &raw).ok());
  double lo = INFINITY, hi = -INFINITY;
  for (double v : truth.intensity.d) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  ASSERT_GT(hi - lo, 1e-2);
  EXPECT_LE(max_diff(truth.intensity, raw.intensity), 1e-5 * std::max(hi - lo, 1.0));
  EXPECT_LE(max_diff(truth.u, raw.u), 1e-4);
  EXPECT_LE(max_diff(truth.v, raw.v), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Shapes, PfadnReference,
                         ::testing::Values(std::array{36, 28, 128, 128}, std::array{36, 28, 8, 8},
                                           std::array{70, 54, 40, 56}, std::array{4, 6, 8, 8},
                                           std::array{50, 22, 24, 10}));

TEST(PfadnDolp, MatchesOpenCvBicubicOfQuarterResolutionStokes) {
  const Model model = random_model(2);
  for (auto [w, h, tile] : {std::array{64, 48, 128}, std::array{90, 34, 24}}) {
    const ImageF mosaic = random_mosaic(w, h, 9);
    cv::Mat q(h / 2, w / 2, CV_32FC1);
    for (int i = 0; i < h / 2; ++i)
      for (int j = 0; j < w / 2; ++j) {
        const float i90 = mosaic.at(2 * j, 2 * i), i45 = mosaic.at(2 * j + 1, 2 * i);
        const float i135 = mosaic.at(2 * j, 2 * i + 1), i0 = mosaic.at(2 * j + 1, 2 * i + 1);
        const float s0 = 0.5f * (i0 + i45 + i90 + i135), s1 = i0 - i90, s2 = i45 - i135;
        q.at<float>(i, j) = std::sqrt(s1 * s1 + s2 * s2) / s0;
      }
    cv::Mat up;
    cv::resize(q, up, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
    EngineOptions o;
    o.threads = 1;
    o.tile_width = o.tile_height = tile;
    o.kernels = reference_layers();
    auto engine = Engine::create(model, o);
    ASSERT_TRUE(engine.ok());
    PolarPlanes planes;
    ASSERT_TRUE((*engine)->run(mosaic, MosaicPhase{}, planes).ok());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        ASSERT_NEAR(planes.dolp.at(x, y), std::clamp(up.at<float>(y, x), 0.0f, 1.0f), 1e-5f) << x << "," << y;
  }
}

TEST(PfadnNetwork, CountsTheMultiplyAccumulatesOfThePaper) {
  // 4,300 MAC per output pixel (the 43.1 GFLOP for a 2448x2048 frame).
  EXPECT_DOUBLE_EQ(macs_per_pixel(), 4300.0);
  EXPECT_EQ(expected_tensors().size(), std::size_t(2 * kLayerCount));
}

} // namespace
