// polarctl demosaic --input REC.h5 --output OUT.h5 as a user runs it: a real polarctl on a
// recording written here, killed with SIGKILL mid-run and rerun with the same arguments
// (the result equals one uninterrupted run, frame for frame and bit for bit), a complete
// output left alone, an output that is the input refused, --confidence and the confidence
// planes of --planes (bit for bit what compute_confidence gives in memory, at each frame's
// recorded gain or --gain-db), and the usage errors of the batch options.
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <gtest/gtest.h>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "child_process.h"
#include "core/mosaic_io.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_factory.h"
#include "kernels/kernel_set.h"
#include "recording/recording_file.h"

namespace polar {
namespace {

namespace fs = std::filesystem;
using recording::RecordingInfo;
using recording::RecordingReader;
using recording::RecordingWriter;
using test::binary;
using test::run_command;

// Enough frames at one thread that a kill or SIGINT after the first few lands mid-run even on
// a fast machine (~60 ms a frame here).
constexpr int kWidth = 320, kHeight = 256, kFrames = 64;

class PolarctlBatchDemosaic : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("polarctl-batch-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    RecordingInfo info;
    info.source = "polarctl_batch_demosaic_test";
    info.camera_serial = "BATCH1";
    info.pixel_format = "Mono12p";
    info.pixel_bits = 12;
    info.width = kWidth;
    info.height = kHeight;
    auto writer = RecordingWriter::create((dir_ / "rec.h5").string(), info);
    ASSERT_TRUE(writer.ok()) << writer.message();
    std::mt19937 rng(99);
    std::uniform_int_distribution<int> noise(0, 300);
    std::vector<std::uint16_t> codes(std::size_t(kWidth) * kHeight);
    for (int i = 0; i < kFrames; ++i) {
      for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x)
          codes[std::size_t(y) * kWidth + x] =
              std::uint16_t(1500 + 1000 * std::sin(0.05 * (x + 3 * i)) * std::cos(0.04 * y) + noise(rng));
      recording::FrameRecord r;
      r.frame_id = r.sequence = std::uint64_t(i + 1);
      r.phase = MosaicPhase{std::uint8_t(i & 1), 0};
      r.gain_db = gain_of(i);
      ASSERT_TRUE((*writer)->append(r, codes).ok());
    }
    ASSERT_TRUE((*writer)->close(true).ok());
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static double gain_of(int frame) { return 6.0 * (frame % 3); } // each frame's recorded gain
  static std::string at(const std::string &name) { return (dir_ / name).string(); }
  static std::vector<std::string> demosaic(const std::string &output, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {binary("client/polarctl"), "demosaic", "--input", at("rec.h5"), "--output",
                                     output, "--method", "pfadn", "--threads", "1"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return argv;
  }
  static fs::path dir_;
};
fs::path PolarctlBatchDemosaic::dir_;

// Every frame's codes, record and planes of `a` and `b` are identical.
void expect_same_recording(const std::string &a_path, const std::string &b_path) {
  auto a = RecordingReader::open(a_path);
  auto b = RecordingReader::open(b_path);
  ASSERT_TRUE(a.ok()) << a.message();
  ASSERT_TRUE(b.ok()) << b.message();
  ASSERT_EQ((*a)->frames(), (*b)->frames());
  EXPECT_EQ((*a)->complete(), (*b)->complete());
  EXPECT_EQ((*a)->info().config, (*b)->info().config);
  std::vector<std::uint16_t> ca, cb;
  std::vector<float> pa, pb;
  for (std::uint64_t i = 0; i < (*a)->frames(); ++i) {
    ASSERT_TRUE((*a)->read_codes(i, ca).ok() && (*b)->read_codes(i, cb).ok());
    EXPECT_EQ(ca, cb) << "frame " << i;
    EXPECT_EQ((*a)->record(i)->sequence, (*b)->record(i)->sequence);
    for (const char *plane : {"s0", "aolp", "dolp"}) {
      ASSERT_TRUE((*a)->read_plane(i, plane, pa).ok() && (*b)->read_plane(i, plane, pb).ok());
      EXPECT_EQ(pa, pb) << plane << " of frame " << i;
    }
  }
}

TEST_F(PolarctlBatchDemosaic, KilledRunResumedEqualsOneRun) {
  auto one = run_command(demosaic(at("one.h5")));
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_NE(one.out.find("demosaiced 64 frames of 320x256 with pfadn (fp32)"), std::string::npos) << one.out;
  EXPECT_NE(one.out.find("(64/64 frames, complete)"), std::string::npos) << one.out;
  // Not a terminal: plain progress lines.
  EXPECT_NE(one.out.find("10/64 frames, "), std::string::npos) << one.out;

  {
    test::ChildProcess killed(demosaic(at("killed.h5"), {"--progress-every", "1"}));
    ASSERT_TRUE(killed.wait_for_output("5/64 frames", std::chrono::seconds(120))) << killed.output();
    ::kill(killed.pid(), SIGKILL);
    (void)killed.stop(SIGKILL, std::chrono::seconds(10));
  }
  {
    auto partial = RecordingReader::open(at("killed.h5"));
    ASSERT_TRUE(partial.ok()) << partial.message();
    EXPECT_GE((*partial)->frames(), 5u);
    EXPECT_LT((*partial)->frames(), std::uint64_t(kFrames)) << "the run was not killed mid-way";
    EXPECT_FALSE((*partial)->complete());
  }
  auto resumed = run_command(demosaic(at("killed.h5")));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("resuming " + at("killed.h5") + " after frame "), std::string::npos) << resumed.out;
  expect_same_recording(at("one.h5"), at("killed.h5"));

  auto again = run_command(demosaic(at("killed.h5")));
  ASSERT_EQ(again.exit_code, 0) << again.out;
  EXPECT_NE(again.out.find("already complete (64 frames); nothing to do"), std::string::npos) << again.out;
}

TEST_F(PolarctlBatchDemosaic, SigintStopsAfterTheFramesInFlightAndTheRerunFinishes) {
  {
    test::ChildProcess run(demosaic(at("interrupted.h5"), {"--progress-every", "1"}));
    ASSERT_TRUE(run.wait_for_output("3/64 frames", std::chrono::seconds(120))) << run.output();
    const auto code = run.stop(SIGINT, std::chrono::seconds(60));
    ASSERT_TRUE(code.has_value()) << run.output();
    EXPECT_EQ(*code, 0) << run.output();
    EXPECT_NE(run.output().find("stopped: rerun the same command to continue after frame "), std::string::npos)
        << run.output();
  }
  {
    auto partial = RecordingReader::open(at("interrupted.h5"));
    ASSERT_TRUE(partial.ok()) << partial.message();
    EXPECT_GE((*partial)->frames(), 3u);
    EXPECT_FALSE((*partial)->complete());
  }
  auto rest = run_command(demosaic(at("interrupted.h5")));
  ASSERT_EQ(rest.exit_code, 0) << rest.out;
  EXPECT_NE(rest.out.find("(64/64 frames, complete)"), std::string::npos) << rest.out;
}

TEST_F(PolarctlBatchDemosaic, MaxFramesThenRerunEqualsOneRun) {
  auto one = run_command(demosaic(at("one-b.h5"), {"--precision", "fp32"}));
  ASSERT_EQ(one.exit_code, 0) << one.out;
  auto part = run_command(demosaic(at("parts.h5"), {"--precision", "fp32", "--max-frames", "7"}));
  ASSERT_EQ(part.exit_code, 0) << part.out;
  EXPECT_NE(part.out.find("--max-frames reached: rerun the same command to continue after frame 7"),
            std::string::npos)
      << part.out;
  auto rest = run_command(demosaic(at("parts.h5"), {"--precision", "fp32"}));
  ASSERT_EQ(rest.exit_code, 0) << rest.out;
  expect_same_recording(at("one-b.h5"), at("parts.h5"));

  // Other settings on the same output: refused, naming --overwrite; with it, redone.
  auto other = run_command(demosaic(at("parts.h5"), {"--precision", "fp32", "--model", at("../nope.pfadn")}));
  EXPECT_EQ(other.exit_code, 1) << other.out;
  auto bilinear = run_command({binary("client/polarctl"), "demosaic", "--input", at("rec.h5"), "--output",
                               at("parts.h5"), "--method", "bilinear"});
  EXPECT_EQ(bilinear.exit_code, 1) << bilinear.out;
  EXPECT_NE(bilinear.out.find("other settings"), std::string::npos) << bilinear.out;
  EXPECT_NE(bilinear.out.find("--overwrite"), std::string::npos) << bilinear.out;
  auto overwritten = run_command({binary("client/polarctl"), "demosaic", "--input", at("rec.h5"), "--output",
                                  at("parts.h5"), "--method", "bilinear", "--overwrite"});
  EXPECT_EQ(overwritten.exit_code, 0) << overwritten.out;
}

// Frame `index` of `recording` demosaiced with bilinear in memory, with compute_confidence's
// planes at `gain_db` (the defaults of docs/confidence.md but `full_well`).
PolarPlanes confidence_in_memory(const std::string &recording, std::uint64_t index, double gain_db,
                                 double full_well = 10500.0) {
  auto reader = RecordingReader::open(recording);
  EXPECT_TRUE(reader.ok()) << reader.message();
  std::vector<std::uint16_t> codes;
  EXPECT_TRUE((*reader)->read_codes(index, codes).ok());
  ImageF mosaic(kWidth, kHeight);
  for (std::size_t k = 0; k < codes.size(); ++k)
    mosaic.data()[k] = float(codes[k]) * (1.0f / 4095.0f);
  DemosaicSettings s;
  s.method = "bilinear";
  auto d = make_demosaicer(s, kernels::select_kernel_set());
  EXPECT_TRUE(d.ok()) << d.message();
  PolarPlanes planes;
  EXPECT_TRUE((*d)->run(mosaic, (*reader)->record(index)->phase, planes).ok());
  ConfidenceSettings settings;
  settings.sensor.full_well_electrons = full_well;
  EXPECT_TRUE(compute_confidence({&mosaic, gain_db, 12}, settings, confidence_calibration("bilinear"), planes).ok());
  return planes;
}

TEST_F(PolarctlBatchDemosaic, ConfidencePlanesEqualComputeConfidenceInMemory) {
  const std::string polarctl = binary("client/polarctl");
  // --confidence adds both planes to --planes; the gain is each frame's /frames row.
  auto h5 = run_command({polarctl, "demosaic", "--input", at("rec.h5"), "--output", at("confidence.h5"), "--method",
                         "bilinear", "--planes", "aolp", "--confidence", "--max-frames", "4"});
  ASSERT_EQ(h5.exit_code, 0) << h5.out;
  {
    auto out = RecordingReader::open(at("confidence.h5"));
    ASSERT_TRUE(out.ok()) << out.message();
    EXPECT_EQ((*out)->info().planes, (std::vector<std::string>{"aolp", "validity", "aolp_sigma"}));
    ASSERT_EQ((*out)->frames(), 4u);
    std::vector<float> validity, sigma;
    for (std::uint64_t i = 0; i < 4; ++i) {
      const PolarPlanes expected = confidence_in_memory(at("rec.h5"), i, gain_of(int(i)));
      ASSERT_TRUE((*out)->read_plane(i, "validity", validity).ok());
      ASSERT_TRUE((*out)->read_plane(i, "aolp_sigma", sigma).ok());
      ASSERT_EQ(validity.size(), expected.validity.size());
      ASSERT_EQ(sigma.size(), expected.aolp_sigma.size());
      EXPECT_TRUE(std::equal(validity.begin(), validity.end(), expected.validity.data(),
                             [](float stored, std::uint8_t bits) { return stored == float(bits); }))
          << "validity of frame " << i;
      EXPECT_TRUE(std::equal(sigma.begin(), sigma.end(), expected.aolp_sigma.data())) << "aolp_sigma of frame " << i;
    }
  }
  // A rerun at another gain is another output: refused, naming --overwrite.
  auto other = run_command({polarctl, "demosaic", "--input", at("rec.h5"), "--output", at("confidence.h5"), "--method",
                            "bilinear", "--planes", "aolp", "--confidence", "--gain-db", "3"});
  EXPECT_EQ(other.exit_code, 1) << other.out;
  EXPECT_NE(other.out.find("other settings"), std::string::npos) << other.out;
  EXPECT_NE(other.out.find("--overwrite"), std::string::npos) << other.out;

  // A directory at --gain-db for every frame: validity.png and aolp_sigma.tiff per frame.
  auto dir = run_command({polarctl, "demosaic", "--input", at("rec.h5"), "--output", at("confidence-dir"), "--method",
                          "bilinear", "--planes", "validity,aolp_sigma", "--gain-db", "12", "--full-well", "9000",
                          "--max-frames", "2"});
  ASSERT_EQ(dir.exit_code, 0) << dir.out;
  for (std::uint64_t i = 0; i < 2; ++i) {
    const PolarPlanes expected = confidence_in_memory(at("rec.h5"), i, 12.0, 9000.0);
    const std::string frame = at("confidence-dir/frame00000" + std::to_string(i + 1));
    const cv::Mat bits = cv::imread(frame + "/validity.png", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(bits.empty()) << frame;
    ASSERT_EQ(bits.type(), CV_8UC1);
    ASSERT_EQ(std::size_t(bits.total()), expected.validity.size());
    EXPECT_TRUE(std::equal(bits.datastart, bits.dataend, expected.validity.data())) << frame;
    auto sigma = read_float_tiff(frame + "/aolp_sigma.tiff");
    ASSERT_TRUE(sigma.ok()) << sigma.message();
    ASSERT_EQ(sigma->size(), expected.aolp_sigma.size());
    EXPECT_TRUE(std::equal(sigma->data(), sigma->data() + sigma->size(), expected.aolp_sigma.data())) << frame;
    EXPECT_FALSE(fs::exists(frame + "/aolp.tiff"));
  }
}

TEST_F(PolarctlBatchDemosaic, BatchUsageErrorsExitTwo) {
  const std::string polarctl = binary("client/polarctl");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--input", at("rec.h5"), "--output-dir", at("x")}, "batch mode writes --output"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--bits", "12"}, "a recording carries its own"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--no-previews"}, "--no-previews is for one image file"},
      {{"--input", at("rec.h5"), "--output-dir", at("x"), "--overwrite"}, "used only in batch mode"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--max-frames", "0"}, "--max-frames '0'"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--planes", "s0,s9"}, "'s9' is not a plane"},
      {{"--input", at("rec.h5"), "--output-dir", at("x"), "--planes", "s0"}, "used only in batch mode"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--planes", "s0,sigma"},
       "accepted: s0, s1, s2, aolp, dolp, validity, aolp_sigma"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--gain-db", "6"},
       "--gain-db is used only with --confidence or validity/aolp_sigma in --planes"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--planes", "s0", "--read-noise", "2"},
       "--read-noise is used only with --confidence"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--confidence", "--gain-db", "60"},
       "--gain-db '60' is not a number in [0, 48]"},
      {{"--input", at("rec.h5"), "--output", at("x.h5"), "--planes", "validity", "--full-well", "0"},
       "--full-well '0' is not a number in [1, 1e+12]"},
  };
  for (const auto &[args, needle] : cases) {
    std::vector<std::string> argv = {polarctl, "demosaic"};
    argv.insert(argv.end(), args.begin(), args.end());
    auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, 2) << needle << "\n" << r.out;
    EXPECT_NE(r.out.find(needle), std::string::npos) << r.out;
  }
  for (const std::string &output : {at("rec.h5"), at("../") + dir_.filename().string() + "/rec.h5"}) {
    auto same = run_command({polarctl, "demosaic", "--input", at("rec.h5"), "--output", output, "--overwrite"});
    EXPECT_EQ(same.exit_code, 1) << same.out;
    EXPECT_NE(same.out.find("is the input itself"), std::string::npos) << same.out;
    EXPECT_TRUE(fs::exists(at("rec.h5")));
  }
  auto missing = run_command({polarctl, "demosaic", "--input", at("missing.h5"), "--output", at("x.h5")});
  EXPECT_EQ(missing.exit_code, 1) << missing.out;
  EXPECT_NE(missing.out.find("missing.h5"), std::string::npos) << missing.out;
  EXPECT_FALSE(fs::exists(at("x.h5")));
}

} // namespace
} // namespace polar
