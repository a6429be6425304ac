// polarctl demosaic as a user runs it: real processes, real files.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sys/mount.h>
#include <sys/resource.h>
#include <unistd.h>

#include "child_process.h"
#include "core/mosaic_io.h"
#include "core/quality_metrics.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using test::binary;
using test::run_command;

// The accuracy of the planes polarctl wrote to `out` against the scene's truth files.
Result<QualityReport> quality_of(const fs::path &out, const fs::path &truth_dir) {
  auto s0 = read_float_tiff((out / "intensity.tiff").string());
  auto aolp = read_float_tiff((out / "aolp.tiff").string());
  auto dolp = read_float_tiff((out / "dolp.tiff").string());
  auto ts0 = read_float_tiff((truth_dir / "truth_s0.tiff").string());
  auto taolp = read_float_tiff((truth_dir / "truth_aolp.tiff").string());
  auto tdolp = read_float_tiff((truth_dir / "truth_dolp.tiff").string());
  for (auto *p : {&s0, &aolp, &dolp, &ts0, &taolp, &tdolp})
    if (!p->ok())
      return Status::error(p->message());
  QualityOptions o;
  o.border = 8;
  return measure_quality(*s0, *aolp, *dolp, *ts0, *taolp, *tdolp, o);
}

class PolarctlDemosaic : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("polarctl-demosaic-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    auto r = run_command({binary("scene/polar-synth"), "--scene", "spheres", "--seed", "3", "--width", "320",
                          "--height", "256", "--output-dir", (dir_ / "scene").string()});
    ASSERT_EQ(r.exit_code, 0) << r.out;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path PolarctlDemosaic::dir_;

TEST_F(PolarctlDemosaic, EveryClassicalMethodWritesPlanesAndPreviewsCloseToTruth) {
  for (const std::string method : {"superpixel", "bilinear", "bicubic"}) {
    SCOPED_TRACE(method);
    const fs::path out = dir_ / method;
    auto r = run_command({binary("client/polarctl"), "demosaic", "--input", (dir_ / "scene/mosaic.png").string(),
                          "--method", method, "--output-dir", out.string(), "--all-planes"});
    ASSERT_EQ(r.exit_code, 0) << r.out;
    EXPECT_NE(r.out.find("demosaiced 320x256"), std::string::npos) << r.out;

    for (const char *extra : {"s0.tiff", "s1.tiff", "s2.tiff"})
      EXPECT_TRUE(fs::exists(out / extra)) << extra;
    auto q = quality_of(out, dir_ / "scene");
    ASSERT_TRUE(q.ok()) << q.message();
    // Loose bounds: the per-method accuracy test holds the tight ones; this checks the
    // files carry the right planes in the right units (a swapped or mis-scaled plane fails).
    EXPECT_GT(q->s0_psnr_db, 20.0);
    EXPECT_LT(q->aolp_mae_deg_masked, 15.0);
    EXPECT_LT(q->dolp_mae, 0.15);

    for (const char *png : {"intensity.png", "aolp.png", "dolp.png", "composite.png"}) {
      const cv::Mat m = cv::imread((out / png).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(m.empty()) << png;
      EXPECT_EQ(m.cols, 320);
      EXPECT_EQ(m.rows, 256);
      EXPECT_EQ(m.depth(), CV_8U);
    }
  }
}

TEST_F(PolarctlDemosaic, TruthDirPrintsAccuracy) {
  auto r = run_command({binary("client/polarctl"), "demosaic", "--input", (dir_ / "scene/mosaic.png").string(),
                        "--method", "bilinear", "--output-dir", (dir_ / "acc").string(), "--truth-dir",
                        (dir_ / "scene").string(), "--no-previews"});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("accuracy bilinear: S0 PSNR"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "acc/intensity.png"));
}

TEST_F(PolarctlDemosaic, ConfidenceWritesTheValidityAndSigmaPlanesAndTheirCoverage) {
  // A noisy 16-bit capture at 12 dB (a quarter of the electrons per full scale).
  const fs::path scene = dir_ / "noisy";
  auto synth = run_command({binary("scene/polar-synth"), "--scene", "spheres", "--seed", "5", "--width", "320",
                            "--height", "256", "--bits", "16", "--scale", "0.5", "--noise", "--full-well", "2636",
                            "--output-dir", scene.string()});
  ASSERT_EQ(synth.exit_code, 0) << synth.out;
  const fs::path out = dir_ / "confidence";
  auto r = run_command({binary("client/polarctl"), "demosaic", "--input", (scene / "mosaic.png").string(), "--bits",
                        "16", "--method", "bilinear", "--output-dir", out.string(), "--no-previews", "--confidence",
                        "--gain-db", "12", "--truth-dir", scene.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const cv::Mat validity = cv::imread((out / "validity.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(validity.empty());
  EXPECT_EQ(validity.depth(), CV_8U);
  EXPECT_EQ(validity.cols, 320);
  double lo = 0, hi = 0;
  cv::minMaxLoc(validity, &lo, &hi);
  EXPECT_LE(hi, 7.0) << "only the three bits";
  EXPECT_GT(cv::countNonZero(validity == 0), 320 * 256 / 2) << "most of a lit scene is valid";
  auto sigma = read_float_tiff((out / "aolp_sigma.tiff").string());
  ASSERT_TRUE(sigma.ok()) << sigma.message();
  for (float v : sigma->span())
    ASSERT_TRUE(v > 0.0f && v <= 0.907f) << v;
  // The calibrated sigma's coverage on this capture, printed from the truth.
  const auto at = r.out.find("true AoLP within +-1 aolp_sigma at ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const double percent = std::stod(r.out.substr(at + std::string("true AoLP within +-1 aolp_sigma at ").size()));
  EXPECT_NEAR(percent, 68.3, 10.0) << r.out;
}

TEST_F(PolarctlDemosaic, UsageErrorsExitTwoAndNameTheProblem) {
  const std::string input = (dir_ / "scene/mosaic.png").string();
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  } cases[] = {
      {{"demosaic"}, "--input is required"},
      {{"demosaic", "--input", input}, "--output-dir is required"},
      {{"demosaic", "--input", input, "--output-dir", "/tmp/x", "--bogus"}, "unknown option --bogus"},
      {{"demosaic", "--input", input, "--output-dir", "/tmp/x", "--phase", "12,3"}, "mosaic phase '12,3'"},
      {{"demosaic", "--input", input, "--output-dir", "/tmp/x", "--bits", "40"}, "--bits '40'"},
      {{"demosaic", "--input", input, "--output-dir"}, "needs a value"},
      {{"demosaic", "--input", input, "--output-dir", "/tmp/x", "--gain-db", "6"}, "--gain-db is used only with --confidence"},
      {{"demosaic", "--input", input, "--output-dir", "/tmp/x", "--confidence", "--gain-db", "60"}, "--gain-db"},
      {{"frobnicate"}, "unknown command 'frobnicate'"},
  };
  for (const auto &c : cases) {
    std::vector<std::string> argv = {binary("client/polarctl")};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in:\n" << r.out;
  }
}

TEST_F(PolarctlDemosaic, BadInputsFailWithReason) {
  auto missing = run_command({binary("client/polarctl"), "demosaic", "--input", "/nonexistent.png",
                              "--output-dir", (dir_ / "m").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.out.find("cannot open image '/nonexistent.png': No such file or directory"), std::string::npos)
      << missing.out;
  auto method = run_command({binary("client/polarctl"), "demosaic", "--input",
                             (dir_ / "scene/mosaic.png").string(), "--method", "magic", "--output-dir",
                             (dir_ / "m").string()});
  EXPECT_EQ(method.exit_code, 1);
  EXPECT_NE(method.out.find("magic"), std::string::npos) << method.out;
}

// A PNG whose IHDR (CRC included) declares width x height, followed by `tail` bytes that
// stand in for its data: the shape of the 124 KB file declaring 8000x8000.
std::string write_declaring_png(const fs::path &path, std::uint32_t width, std::uint32_t height, std::size_t tail) {
  std::string b = "\x89PNG\r\n\x1a\n";
  auto be32 = [&b](std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8)
      b += char(v >> s);
  };
  be32(13);
  std::string chunk = "IHDR";
  for (std::uint32_t v : {width, height})
    for (int s = 24; s >= 0; s -= 8)
      chunk += char(v >> s);
  chunk += std::string("\x10\x00\x00\x00\x00", 5); // 16-bit grayscale
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char c : chunk) {
    crc ^= c;
    for (int k = 0; k < 8; ++k)
      crc = (crc & 1) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
  }
  b += chunk;
  be32(crc ^ 0xFFFFFFFFu);
  b += std::string(tail, '\x55');
  std::ofstream(path, std::ios::binary) << b;
  return path.string();
}

std::vector<std::string> entries(const fs::path &dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto &e : fs::directory_iterator(dir, ec))
    out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string joined(const std::vector<std::string> &names) {
  std::string s;
  for (const auto &n : names)
    s += n + " ";
  return s;
}

TEST_F(PolarctlDemosaic, HugeDeclaredPngIsRefusedFromItsHeaderAtOnce) {
  for (auto [w, h] : {std::pair<std::uint32_t, std::uint32_t>{8000, 8000}, {20000, 20000}}) {
    const std::string name = "declares" + std::to_string(w) + ".png";
    const std::string input = write_declaring_png(dir_ / name, w, h, 124 * 1024);
    const fs::path out = dir_ / ("huge-out" + std::to_string(w));
    const auto start = std::chrono::steady_clock::now();
    auto r = run_command({binary("client/polarctl"), "demosaic", "--input", input, "--output-dir", out.string()},
                         std::chrono::seconds(30));
    const auto took = std::chrono::steady_clock::now() - start;
    EXPECT_EQ(r.exit_code, 1) << r.out;
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    for (const std::string &part : {input, size, std::string("more than the limit of 33554432 pixels"),
                                    std::string("--max-pixels N raises it")})
      EXPECT_NE(r.out.find(part), std::string::npos) << "expected '" << part << "' in:\n" << r.out;
    EXPECT_LT(took, std::chrono::seconds(5)) << "refused from the header, not after decoding";
    EXPECT_TRUE(entries(out).empty()) << joined(entries(out));
  }
  // Ground truth files are capped the same way.
  fs::create_directories(dir_ / "huge-truth");
  for (const char *t : {"truth_s0.tiff", "truth_aolp.tiff", "truth_dolp.tiff"})
    fs::copy_file(dir_ / "scene" / t, dir_ / "huge-truth" / t, fs::copy_options::overwrite_existing);
  write_declaring_png(dir_ / "huge-truth/truth_aolp.tiff", 20000, 20000, 1000);
  auto truth = run_command({binary("client/polarctl"), "demosaic", "--input", (dir_ / "scene/mosaic.png").string(),
                            "--output-dir", (dir_ / "huge-truth-out").string(), "--no-previews", "--truth-dir",
                            (dir_ / "huge-truth").string()});
  EXPECT_EQ(truth.exit_code, 1) << truth.out;
  EXPECT_NE(truth.out.find("truth_aolp.tiff' declares a 20000x20000 image"), std::string::npos) << truth.out;
}

TEST_F(PolarctlDemosaic, MaxPixelsSetsTheCap) {
  const std::string input = (dir_ / "scene/mosaic.png").string(); // 320x256 = 81920 pixels
  auto below = run_command({binary("client/polarctl"), "demosaic", "--input", input, "--output-dir",
                            (dir_ / "cap-below").string(), "--max-pixels", "81919"});
  EXPECT_EQ(below.exit_code, 1) << below.out;
  EXPECT_NE(below.out.find("320x256 image (81920 pixels), more than the limit of 81919 pixels"), std::string::npos)
      << below.out;
  auto at = run_command({binary("client/polarctl"), "demosaic", "--input", input, "--output-dir",
                         (dir_ / "cap-at").string(), "--max-pixels", "81920", "--no-previews"});
  EXPECT_EQ(at.exit_code, 0) << at.out;
  EXPECT_TRUE(fs::exists(dir_ / "cap-at/aolp.tiff"));
  // A raised cap lets a file through that the default refuses: the 8000x8000 header passes
  // the check and the decoder then finds the data missing (an ordinary read error).
  const std::string big = write_declaring_png(dir_ / "raise.png", 8000, 8000, 100);
  auto raised = run_command({binary("client/polarctl"), "demosaic", "--input", big, "--output-dir",
                             (dir_ / "cap-raised").string(), "--max-pixels", "64000000"},
                            std::chrono::seconds(60));
  EXPECT_EQ(raised.exit_code, 1) << raised.out;
  EXPECT_EQ(raised.out.find("more than the limit"), std::string::npos) << raised.out;
  auto bad = run_command({binary("client/polarctl"), "demosaic", "--input", input, "--output-dir",
                          (dir_ / "cap-bad").string(), "--max-pixels", "0"});
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--max-pixels"), std::string::npos) << bad.out;
  auto help = run_command({binary("client/polarctl"), "demosaic", "--help"});
  EXPECT_NE(help.out.find("--max-pixels"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("33554432"), std::string::npos) << help.out;
}

// A run whose writes fail leaves nothing that looks finished: no truncated aolp.tiff, no
// temporary file, and what was in the directory before is untouched.
void expect_failed_run_leaves_nothing(const fs::path &out, const fs::path &input) {
  auto r = run_command({binary("client/polarctl"), "demosaic", "--input", input.string(), "--output-dir",
                        out.string(), "--all-planes"});
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("could not write '" + out.string() + "/"), std::string::npos) << r.out;
  EXPECT_EQ(entries(out), (std::vector<std::string>{"before.txt"})) << joined(entries(out));
}

TEST_F(PolarctlDemosaic, AFailedWriteLeavesNoOutputFile) {
  // The file size limit makes the first plane's write fail part-way, as a full disk does
  // (SIGXFSZ ignored, so write() returns EFBIG); polarctl inherits both. It works without
  // root; AFullDiskLeavesNoOutputFile has planes already staged when the disk fills.
  const fs::path out = dir_ / "fsize-out";
  fs::create_directories(out);
  std::ofstream(out / "before.txt") << "x";
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  rlimit small = old;
  small.rlim_cur = 200 * 1024; // the first plane (320 KB) does not fit
  auto *previous = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  expect_failed_run_leaves_nothing(out, dir_ / "scene/mosaic.png");
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
}

TEST_F(PolarctlDemosaic, AFullDiskLeavesNoOutputFile) {
  // A real full disk: a 600 KB tmpfs holds the first two planes (320 KB each) but not the third.
  const fs::path mnt = dir_ / "tmpfs";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=600k") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno)
                 << "); AFailedWriteLeavesNoOutputFile covers the case with a file size limit";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  std::ofstream(mnt / "before.txt") << "x";
  expect_failed_run_leaves_nothing(mnt, dir_ / "scene/mosaic.png");
  auto r = run_command({binary("client/polarctl"), "demosaic", "--input", (dir_ / "scene/mosaic.png").string(),
                        "--output-dir", mnt.string(), "--all-planes"});
  EXPECT_NE(r.out.find("No space left on device"), std::string::npos) << r.out;
}

TEST_F(PolarctlDemosaic, OptionsTheMethodIgnoresAreUsageErrors) {
  const std::string input = (dir_ / "scene/mosaic.png").string();
  const fs::path model = fs::path(POLAR_SOURCE_DIR) / "models/pfadn-default.pfadn";
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  } cases[] = {
      {{"--method", "bilinear", "--model", model.string()},
       "--model is used only by --method pfadn; --method bilinear ignores it"},
      {{"--model", model.string()}, "--method bilinear ignores it"}, // bilinear is the default
      {{"--method", "superpixel", "--threads", "4"}, "--threads is used only by --method pfadn"},
      {{"--method", "bicubic", "--threads", "2", "--model", model.string()}, "--model is used only"},
  };
  for (const auto &c : cases) {
    std::vector<std::string> argv = {binary("client/polarctl"), "demosaic", "--input", input, "--output-dir",
                                     (dir_ / "ignored").string()};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in:\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(dir_ / "ignored")) << "a usage error writes nothing";
}

TEST_F(PolarctlDemosaic, HelpListsOptions) {
  auto r = run_command({binary("client/polarctl"), "demosaic", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--method"), std::string::npos);
  auto top = run_command({binary("client/polarctl"), "--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("demosaic"), std::string::npos);
}

} // namespace
} // namespace polar

namespace polar {
namespace {

// The model shipped in models/ is what `--method pfadn` uses without --model (the daemon
// resolves the same default, demosaic/demosaic_factory.cpp), and it carries provenance.
TEST_F(PolarctlDemosaic, PfadnWithoutModelUsesTheShippedDefaultModel) {
  const fs::path model = fs::path(POLAR_SOURCE_DIR) / "models/pfadn-default.pfadn";
  ASSERT_TRUE(fs::exists(model)) << model << " is part of the repository";
  auto info = run_command({binary("client/polarctl"), "model", "info", model.string()});
  ASSERT_EQ(info.exit_code, 0) << info.out;
  EXPECT_NE(info.out.find("pfadn-polard-default"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("polard training"), std::string::npos) << info.out;

  const fs::path out = dir_ / "pfadn-default";
  auto r = run_command({binary("client/polarctl"), "demosaic", "--input", (dir_ / "scene/mosaic.png").string(),
                        "--method", "pfadn", "--output-dir", out.string(), "--no-previews"});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto q = quality_of(out, dir_ / "scene");
  ASSERT_TRUE(q.ok()) << q.message();
  std::cout << "default model on spheres 320x256: S0 " << q->s0_psnr_db << " dB, AoLP " << q->aolp_mae_deg_masked
            << " deg (masked)\n";
  // A trained network, not an untrained or mis-scaled one (those land far below: a
  // random model gives ~10 dB and ~45 degrees); docs/accuracy.md has the real table.
  EXPECT_GT(q->s0_psnr_db, 28.0);
  EXPECT_LT(q->aolp_mae_deg_masked, 8.0);
}

// The golden conformance of the authors' network, end to end through the CLI: import the
// published weights, demosaic the golden mosaic, compare with the golden raw intensity
// (the model file says how raw intensity maps to S0).
TEST(PolarctlPfadn, ImportedAuthorsModelReproducesGoldenIntensity) {
  const fs::path shared = POLAR_SHARED_DIR;
  const fs::path h5 = shared / "models/PFADN_camera_model_14_11.h5";
  const fs::path golden = shared / "golden";
  if (!fs::exists(h5) || !fs::exists(golden / "crop100x150.png"))
    GTEST_SKIP() << "shared data absent (" << h5 << ", " << golden << "): conformance needs ../shared";
  const fs::path dir = fs::temp_directory_path() / ("polarctl-pfadn-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string model = (dir / "camera.pfadn").string();
  auto import = run_command({binary("client/polarctl"), "model", "import-keras", h5.string(), "-o", model});
  ASSERT_EQ(import.exit_code, 0) << import.out;
  auto info = run_command({binary("client/polarctl"), "model", "info", model});
  ASSERT_EQ(info.exit_code, 0) << info.out;

  auto r = run_command({binary("client/polarctl"), "demosaic", "--input", (golden / "crop100x150.png").string(),
                        "--method", "pfadn", "--model", model, "--output-dir", (dir / "out").string()});
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto ours = read_float_tiff((dir / "out/intensity.tiff").string());
  auto theirs = read_float_tiff((golden / "crop100x150.PFADN_camera_model_14_11.intensity.tiff").string());
  ASSERT_TRUE(ours.ok() && theirs.ok());
  ASSERT_EQ(ours->size(), theirs->size());
  // This model's raw intensity means S0 (model info says so), so the files compare 1:1
  // wherever S0 is not clamped at 0.
  float max_diff = 0, lo = 1e9f, hi = -1e9f;
  for (std::size_t i = 0; i < ours->size(); ++i) {
    const float t = theirs->data()[i];
    lo = std::min(lo, t);
    hi = std::max(hi, t);
    if (t > 0)
      max_diff = std::max(max_diff, std::abs(ours->data()[i] - t));
  }
  EXPECT_LE(max_diff, 1e-4f * (hi - lo));
  fs::remove_all(dir);
}

} // namespace
} // namespace polar
