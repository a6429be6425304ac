// Conformance with the authors' network: the engine, through the same Demosaicer path
// that `polarctl demosaic` and the daemon use (default 128x128 tiles, thread pool),
// reproduces the golden raw outputs of ../shared/golden (whole-image inference of an
// independent re-implementation of the authors' Keras model).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "demosaic/pfadn/model_file.h"
#include "demosaic/pfadn/pfadn_demosaicer.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar;
using namespace pfadn_test;

struct GoldenCase {
  std::string input, weights, intensity, u, v;
  int width = 0, height = 0;
};

// index.json is a flat list of flat objects with string and integer values.
std::vector<GoldenCase> read_index(const std::filesystem::path &path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<GoldenCase> cases;
  for (std::size_t open = text.find('{'); open != std::string::npos; open = text.find('{', open + 1)) {
    const std::string obj = text.substr(open, text.find('}', open) - open);
    auto field = [&](const std::string &key) {
      std::size_t p = obj.find("\"" + key + "\"");
      if (p == std::string::npos)
        return std::string();
      p = obj.find(':', p) + 1;
      while (p < obj.size() && (obj[p] == ' ' || obj[p] == '"'))
        ++p;
      std::size_t end = p;
      while (end < obj.size() && obj[end] != '"' && obj[end] != ',' && obj[end] != '\n')
        ++end;
      return obj.substr(p, end - p);
    };
    GoldenCase c{field("input"), field("weights"), field("intensity"), field("u"), field("v"), 0, 0};
    c.width = std::atoi(field("width").c_str());
    c.height = std::atoi(field("height").c_str());
    cases.push_back(c);
  }
  return cases;
}

ImageF read_plane(const std::filesystem::path &path) {
  const cv::Mat m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ImageF out;
  if (m.empty() || m.type() != CV_32FC1) {
    ADD_FAILURE() << "cannot read float TIFF " << path;
    return out;
  }
  out.resize(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<float>(y), m.ptr<float>(y) + m.cols, out.row(y));
  return out;
}

ImageF read_mosaic_png(const std::filesystem::path &path) {
  const cv::Mat m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ImageF out;
  if (m.empty() || m.type() != CV_8UC1) {
    ADD_FAILURE() << "cannot read 8-bit mosaic " << path;
    return out;
  }
  out.resize(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      out.at(x, y) = float(m.at<std::uint8_t>(y, x)) / 255.0f;
  return out;
}

class PfadnGolden : public ::testing::Test {
protected:
  void SetUp() override {
    PFADN_REQUIRE_SHARED(golden_dir() / "index.json");
    PFADN_REQUIRE_SHARED(models_dir());
  }
};

TEST_F(PfadnGolden, EveryCaseMatchesThroughTheDemosaicer) {
  const auto cases = read_index(golden_dir() / "index.json");
  ASSERT_GE(cases.size(), 8u);
  const auto tmp = std::filesystem::path(::testing::TempDir()) / "pfadn_golden";
  std::filesystem::create_directories(tmp);
  std::map<std::string, std::unique_ptr<PfadnDemosaicer>> demosaicers;
  for (const GoldenCase &c : cases) {
    SCOPED_TRACE(c.input + " with " + c.weights);
    const std::string stem = std::filesystem::path(c.weights).stem().string();
    auto &d = demosaicers[stem];
    if (!d) {
      // As a user would: import to a model file, then load that file.
      const pfadn::Model &model = imported_model(stem);
      ASSERT_FALSE(model.tensors.empty());
      const std::string file = (tmp / (stem + ".pfadn")).string();
      ASSERT_TRUE(pfadn::save_model_file(model, file).ok());
      pfadn::EngineOptions options; // the daemon's defaults: 128x128 tiles, the selected tier
      options.kernels = kernels::select_kernel_set();
      auto made = make_pfadn_demosaicer(file, options);
      ASSERT_TRUE(made.ok()) << made.message();
      d = std::move(*made);
    }
    const ImageF mosaic = read_mosaic_png(golden_dir() / c.input);
    ASSERT_EQ(mosaic.width(), c.width);
    ASSERT_EQ(mosaic.height(), c.height);
    const ImageF gi = read_plane(golden_dir() / c.intensity);
    const ImageF gu = read_plane(golden_dir() / c.u);
    const ImageF gv = read_plane(golden_dir() / c.v);

    PolarPlanes planes;
    pfadn::RawOutputs raw;
    ASSERT_TRUE(d->demosaic_with_raw(mosaic, MosaicPhase{}, planes, raw).ok());

    float lo = INFINITY, hi = -INFINITY;
    for (float v : gi.span()) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    int x = 0, y = 0;
    const float di = max_abs_diff(raw.intensity, gi, &x, &y);
    EXPECT_LE(di, 1e-4f * (hi - lo)) << "intensity at (" << x << "," << y << ")";
    EXPECT_LE(max_abs_diff(raw.u, gu, &x, &y), 1e-4f) << "u at (" << x << "," << y << ")";
    EXPECT_LE(max_abs_diff(raw.v, gv, &x, &y), 1e-4f) << "v at (" << x << "," << y << ")";

    // AoLP in the authors' convention, -0.5 atan2(v, u), where DoLP > 0.02; physical S0.
    const float scale = d->engine().model().intensity_to_s0();
    double worst_deg = 0.0;
    int checked = 0;
    for (int yy = 0; yy < c.height; ++yy)
      for (int xx = 0; xx < c.width; ++xx) {
        ASSERT_NEAR(planes.s0.at(xx, yy), std::max(scale * gi.at(xx, yy), 0.0f), 2e-4f);
        if (planes.dolp.at(xx, yy) <= 0.02f)
          continue;
        const double truth = -0.5 * std::atan2(double(gv.at(xx, yy)), double(gu.at(xx, yy)));
        double diff = std::fmod(std::abs(double(planes.aolp.at(xx, yy)) - truth), M_PI);
        diff = std::min(diff, M_PI - diff);
        worst_deg = std::max(worst_deg, diff * 180.0 / M_PI);
        ++checked;
      }
    std::printf("  %-18s %-26s max|d| intensity %.2e (range %.3f), u %.2e, v %.2e, AoLP %.5f deg\n",
                c.input.c_str(), stem.c_str(), double(di), double(hi - lo), double(max_abs_diff(raw.u, gu)),
                double(max_abs_diff(raw.v, gv)), worst_deg);
    EXPECT_GT(checked, c.width * c.height / 10);
    EXPECT_LE(worst_deg, 0.01);
  }
}

TEST_F(PfadnGolden, IntensityMeaningIsRecordedPerWeightFile) {
  EXPECT_EQ(imported_model("PFADN_mitsuba_weights").intensity_meaning, pfadn::IntensityMeaning::HalfS0);
  EXPECT_EQ(imported_model("PFADN_camera_model_14_11").intensity_meaning, pfadn::IntensityMeaning::S0);
}

} // namespace
