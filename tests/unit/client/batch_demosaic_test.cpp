// polarctl demosaic's batch mode (client/batch_*.h): a 5-frame recording through the batch
// loop into OUT.h5 equals a per-frame in-memory demosaic of the same codes (bilinear and
// PFADN); a partial run (--max-frames) resumed gives the same file content as one run;
// directory inputs (recorded-frame layout, plain PNGs) and directory outputs; --planes;
// the confidence planes (validity as uint8, aolp_sigma) equal compute_confidence in memory at
// each frame's recorded gain or the one given, and a resume with other confidence settings is
// refused; bad inputs and refused resumes are named; the progress texts.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <unistd.h>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "batch_command.h"
#include "batch_progress.h"
#include "batch_runner.h"
#include "batch_sink.h"
#include "batch_source.h"
#include "core/mosaic_io.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_factory.h"
#include "kernels/kernel_set.h"
#include "recorded_frame.h"
#include "recording/recording_file.h"

namespace polarctl {
namespace {

namespace fs = std::filesystem;
using polar::recording::RecordingInfo;
using polar::recording::RecordingReader;
using polar::recording::RecordingWriter;

constexpr int kWidth = 96, kHeight = 64, kBits = 12, kFrames = 5;

class BatchDemosaicTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("batch-demosaic-" + std::to_string(::getpid()) + "-" +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string &name) const { return (dir_ / name).string(); }

  // Smooth scene + a polarised pattern + noise, one seed per frame; phases cycle.
  static std::vector<std::uint16_t> frame_codes(int index) {
    std::mt19937 rng(1234u + unsigned(index));
    std::uniform_int_distribution<int> noise(-40, 40);
    std::vector<std::uint16_t> codes(std::size_t(kWidth) * kHeight);
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const double v = 1800 + 900 * std::sin(0.07 * x + 0.3 * index) * std::cos(0.05 * y) + 300 * ((x & 1) + (y & 1)) +
                         noise(rng);
        codes[std::size_t(y) * kWidth + x] = std::uint16_t(std::clamp(v, 0.0, 4095.0));
      }
    return codes;
  }
  static polar::recording::FrameRecord frame_record(int index) {
    polar::recording::FrameRecord r;
    r.frame_id = 100 + std::uint64_t(index);
    r.sequence = 1 + std::uint64_t(index);
    r.session = 7;
    r.timestamp_ns = 1'000'000'000ull + std::uint64_t(index) * 41'666'667ull;
    r.host_timestamp_ns = 1'800'000'000'000'000'000ull + std::uint64_t(index) * 41'666'667ull;
    r.exposure_us = 8000 + index;
    r.gain_db = 1.5;
    r.phase = polar::MosaicPhase{std::uint8_t(index & 1), std::uint8_t((index >> 1) & 1)};
    r.lost_before = index == 3 ? 2 : 0;
    return r;
  }
  // frame_codes with a saturated, a dark and an unpolarised (uniform) block: every validity bit.
  static std::vector<std::uint16_t> flagged_codes(int index) {
    auto codes = frame_codes(index);
    for (int y = 10; y < 20; ++y)
      for (int x = 10; x < 20; ++x) {
        codes[std::size_t(y) * kWidth + x] = 4095;
        codes[std::size_t(y) * kWidth + x + 30] = 5;
        codes[std::size_t(y) * kWidth + x + 60] = 2000;
      }
    return codes;
  }
  // REC.h5: kFrames frames of 12-bit codes with one loss row, like polarctl record writes.
  std::string make_recording(const std::string &name = "rec.h5",
                             std::vector<std::uint16_t> (*codes)(int) = frame_codes) const {
    RecordingInfo info;
    info.source = "test";
    info.camera_serial = "TEST1";
    info.camera_vendor = "polard tests";
    info.camera_model = "batch";
    info.pixel_format = "Mono12p";
    info.pixel_bits = kBits;
    info.width = kWidth;
    info.height = kHeight;
    info.config = "[camera]\nserial = TEST1\n";
    auto writer = RecordingWriter::create(path(name), info);
    EXPECT_TRUE(writer.ok()) << writer.message();
    for (int i = 0; i < kFrames; ++i) {
      if (i == 3) {
        EXPECT_TRUE((*writer)->add_loss({3, 2, polar::recording::LossCause::SequenceGap}).ok());
      }
      EXPECT_TRUE((*writer)->append(frame_record(i), codes(i)).ok());
    }
    EXPECT_TRUE((*writer)->close(true).ok());
    return path(name);
  }

  static std::unique_ptr<polar::FrameDemosaicer> demosaicer(const std::string &method) {
    polar::DemosaicSettings s;
    s.method = method;
    s.threads = 2;
    auto d = polar::make_demosaicer(s, polar::kernels::select_kernel_set());
    EXPECT_TRUE(d.ok()) << d.message();
    return std::move(*d);
  }

  // Runs the batch of `input` into `output` with `method`; the result or the error.
  polar::Result<BatchResult> batch(const std::string &input, const std::string &output, const std::string &method,
                                   std::uint64_t max_frames = 0, bool overwrite = false) {
    auto source = open_batch_source(input, {});
    if (!source.ok())
      return source.status();
    BatchSinkOptions so;
    so.settings_text = batch_settings_text(input, method, "", "fp32", 320, (*source)->info().config);
    so.overwrite = overwrite;
    auto sink = open_batch_sink(output, **source, so);
    if (!sink.ok())
      return sink.status();
    auto d = demosaicer(method);
    BatchRunOptions o;
    o.max_frames = max_frames;
    return run_batch(**source, **sink, *d, o);
  }

  // Every plane of OUT.h5 equals a per-frame in-memory run of `method` on the input's codes.
  void expect_planes_equal_in_memory(const std::string &output, const std::string &method) {
    auto out = RecordingReader::open(output);
    ASSERT_TRUE(out.ok()) << out.message();
    ASSERT_EQ((*out)->frames(), std::uint64_t(kFrames));
    EXPECT_TRUE((*out)->complete());
    EXPECT_EQ((*out)->info().planes, (std::vector<std::string>{"s0", "aolp", "dolp"}));
    auto d = demosaicer(method);
    std::vector<std::uint16_t> codes;
    std::vector<float> plane;
    for (int i = 0; i < kFrames; ++i) {
      ASSERT_TRUE((*out)->read_codes(std::uint64_t(i), codes).ok());
      EXPECT_EQ(codes, frame_codes(i)) << "frame " << i;
      auto record = (*out)->record(std::uint64_t(i));
      ASSERT_TRUE(record.ok());
      EXPECT_EQ(record->frame_id, frame_record(i).frame_id);
      EXPECT_EQ(record->sequence, frame_record(i).sequence);
      EXPECT_EQ(record->host_timestamp_ns, frame_record(i).host_timestamp_ns);
      EXPECT_EQ(record->phase, frame_record(i).phase);
      EXPECT_EQ(record->lost_before, frame_record(i).lost_before);
      polar::ImageF mosaic(kWidth, kHeight);
      for (std::size_t k = 0; k < codes.size(); ++k)
        mosaic.data()[k] = float(codes[k]) * (1.0f / 4095.0f);
      polar::PolarPlanes planes;
      ASSERT_TRUE(d->run(mosaic, frame_record(i).phase, planes).ok());
      const std::pair<const char *, const polar::ImageF *> expected[] = {
          {"s0", &planes.s0}, {"aolp", &planes.aolp}, {"dolp", &planes.dolp}};
      for (const auto &[name, image] : expected) {
        ASSERT_TRUE((*out)->read_plane(std::uint64_t(i), name, plane).ok()) << name;
        ASSERT_EQ(plane.size(), image->size());
        EXPECT_TRUE(std::equal(plane.begin(), plane.end(), image->data())) << name << " of frame " << i;
      }
    }
  }

  fs::path dir_;
};

TEST_F(BatchDemosaicTest, RecordingToRecordingEqualsInMemoryDemosaicBilinear) {
  const auto rec = make_recording();
  auto r = batch(rec, path("out.h5"), "bilinear");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->written, std::uint64_t(kFrames));
  EXPECT_TRUE(r->finished);
  expect_planes_equal_in_memory(path("out.h5"), "bilinear");
  auto out = RecordingReader::open(path("out.h5"));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ((*out)->info().source, "polarctl demosaic");
  EXPECT_EQ((*out)->info().camera_serial, "TEST1");
  EXPECT_EQ((*out)->info().pixel_bits, kBits);
  EXPECT_NE((*out)->info().config.find("method = bilinear"), std::string::npos) << (*out)->info().config;
  EXPECT_NE((*out)->info().config.find("input = " + rec), std::string::npos);
  EXPECT_NE((*out)->info().config.find("serial = TEST1"), std::string::npos); // the input's config kept
  EXPECT_EQ((*out)->frames_lost(), 2u);                                       // the input's losses kept
  ASSERT_EQ((*out)->losses().size(), 1u);
  EXPECT_EQ((*out)->losses()[0].cause, polar::recording::LossCause::SequenceGap);
}

TEST_F(BatchDemosaicTest, RecordingToRecordingEqualsInMemoryDemosaicPfadn) {
  const auto rec = make_recording();
  auto r = batch(rec, path("out.h5"), "pfadn");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r->finished);
  expect_planes_equal_in_memory(path("out.h5"), "pfadn");
}

TEST_F(BatchDemosaicTest, PartialRunResumedEqualsOneRun) {
  const auto rec = make_recording();
  ASSERT_TRUE(batch(rec, path("one.h5"), "bilinear").ok());
  auto first = batch(rec, path("parts.h5"), "bilinear", 2);
  ASSERT_TRUE(first.ok()) << first.message();
  EXPECT_EQ(first->written, 2u);
  EXPECT_FALSE(first->finished);
  {
    auto partial = RecordingReader::open(path("parts.h5"));
    ASSERT_TRUE(partial.ok());
    EXPECT_EQ((*partial)->frames(), 2u);
    EXPECT_FALSE((*partial)->complete());
  }
  auto second = batch(rec, path("parts.h5"), "bilinear", 1);
  ASSERT_TRUE(second.ok()) << second.message();
  EXPECT_EQ(second->written, 1u);
  auto rest = batch(rec, path("parts.h5"), "bilinear");
  ASSERT_TRUE(rest.ok()) << rest.message();
  EXPECT_EQ(rest->written, 2u);
  EXPECT_TRUE(rest->finished);
  expect_planes_equal_in_memory(path("parts.h5"), "bilinear");

  auto one = RecordingReader::open(path("one.h5"));
  auto parts = RecordingReader::open(path("parts.h5"));
  ASSERT_TRUE(one.ok() && parts.ok());
  EXPECT_EQ((*one)->frames_lost(), (*parts)->frames_lost());
  EXPECT_EQ((*one)->losses().size(), (*parts)->losses().size()); // not copied twice by the resume
  EXPECT_EQ((*one)->info().config, (*parts)->info().config);
  std::vector<float> a, b;
  for (std::uint64_t i = 0; i < kFrames; ++i)
    for (const char *plane : {"s0", "aolp", "dolp"}) {
      ASSERT_TRUE((*one)->read_plane(i, plane, a).ok());
      ASSERT_TRUE((*parts)->read_plane(i, plane, b).ok());
      EXPECT_EQ(a, b) << plane << " of frame " << i;
    }

  // Complete now: a rerun has nothing to do; --overwrite starts over.
  auto source = open_batch_source(rec, {});
  ASSERT_TRUE(source.ok());
  BatchSinkOptions so;
  so.settings_text = batch_settings_text(rec, "bilinear", "", "fp32", 320, (*source)->info().config);
  auto sink = open_batch_sink(path("parts.h5"), **source, so);
  ASSERT_TRUE(sink.ok()) << sink.message();
  EXPECT_TRUE((*sink)->complete());
  EXPECT_EQ((*sink)->frames_done(), std::uint64_t(kFrames));
  auto again = batch(rec, path("parts.h5"), "bilinear", 1, /*overwrite=*/true);
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(again->written, 1u);
}

TEST_F(BatchDemosaicTest, ResumeWithOtherSettingsIsRefusedNamingOverwrite) {
  const auto rec = make_recording();
  ASSERT_TRUE(batch(rec, path("out.h5"), "bilinear", 2).ok());
  auto other = batch(rec, path("out.h5"), "bicubic");
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.message().find("other settings"), std::string::npos) << other.message();
  EXPECT_NE(other.message().find("--overwrite"), std::string::npos) << other.message();
}

TEST_F(BatchDemosaicTest, BadInputsAreNamed) {
  auto missing = open_batch_source(path("missing.h5"), {});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("missing.h5"), std::string::npos) << missing.message();

  std::ofstream(path("text.h5")) << "not an HDF5 file\n";
  auto text = open_batch_source(path("text.h5"), {});
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.message().find("text.h5"), std::string::npos) << text.message();

  fs::create_directories(path("empty"));
  auto empty = open_batch_source(path("empty"), {});
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.message().find("no frameNNNNNN"), std::string::npos) << empty.message();

  std::ofstream(path("mosaic.png")) << "x";
  auto single = open_batch_source(path("mosaic.png"), {});
  ASSERT_FALSE(single.ok());
  EXPECT_NE(single.message().find("--output-dir"), std::string::npos) << single.message();

  // A directory of mixed sizes: the odd file is named before anything is computed.
  fs::create_directories(path("mixed"));
  cv::imwrite(path("mixed/a.png"), cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(1000)));
  cv::imwrite(path("mixed/b.png"), cv::Mat(kHeight, kWidth + 2, CV_16UC1, cv::Scalar(1000)));
  auto mixed = open_batch_source(path("mixed"), {});
  ASSERT_FALSE(mixed.ok());
  EXPECT_NE(mixed.message().find("b.png"), std::string::npos) << mixed.message();
  EXPECT_NE(mixed.message().find("one size"), std::string::npos) << mixed.message();

  // An output that is not a recording of ours.
  const auto rec = make_recording();
  std::ofstream(path("junk.h5")) << "junk";
  auto junk = batch(rec, path("junk.h5"), "bilinear");
  ASSERT_FALSE(junk.ok());
  EXPECT_NE(junk.message().find("junk.h5"), std::string::npos) << junk.message();
  EXPECT_NE(junk.message().find("--overwrite"), std::string::npos) << junk.message();
}

TEST_F(BatchDemosaicTest, RecordedFrameDirectoryToRecording) {
  // polarctl record's layout: bits and phase from each meta.json, the header's ids kept.
  for (int i = 0; i < kFrames; ++i) {
    polar::v1::FrameHeader h;
    h.set_camera_serial("REC7");
    h.set_pixel_format("Mono12p");
    h.set_pixel_bits(kBits);
    h.set_sequence(std::uint64_t(1 + i));
    h.set_frame_id(std::uint64_t(100 + i));
    h.set_host_timestamp_ns(frame_record(i).host_timestamp_ns);
    h.mutable_mosaic_phase()->set_dx(frame_record(i).phase.dx);
    h.mutable_mosaic_phase()->set_dy(frame_record(i).phase.dy);
    RawCodes raw{kWidth, kHeight, kBits, frame_codes(i)};
    ASSERT_TRUE(write_recorded_frame(path("recorded"), recorded_frame_name(std::uint64_t(i + 1)), "REC7/polar", h, raw).ok());
  }
  auto r = batch(path("recorded"), path("out.h5"), "bilinear");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->written, std::uint64_t(kFrames));
  auto out = RecordingReader::open(path("out.h5"));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ((*out)->info().camera_serial, "REC7");
  EXPECT_EQ((*out)->info().pixel_bits, kBits);
  std::vector<std::uint16_t> codes;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE((*out)->read_codes(std::uint64_t(i), codes).ok());
    EXPECT_EQ(codes, frame_codes(i));
    auto record = (*out)->record(std::uint64_t(i));
    ASSERT_TRUE(record.ok());
    EXPECT_EQ(record->frame_id, std::uint64_t(100 + i));
    EXPECT_EQ(record->phase, frame_record(i).phase);
  }
}

TEST_F(BatchDemosaicTest, PlainImageDirectoryToDirectoryResumes) {
  fs::create_directories(path("pngs"));
  for (int i = 0; i < 3; ++i) {
    auto codes = frame_codes(i);
    cv::imwrite(path("pngs/shot" + std::to_string(i) + ".png"), cv::Mat(kHeight, kWidth, CV_16UC1, codes.data()));
  }
  polar::DemosaicSettings s;
  BatchSourceOptions o;
  o.bits = kBits;
  auto source = open_batch_source(path("pngs"), o);
  ASSERT_TRUE(source.ok()) << source.message();
  EXPECT_EQ((*source)->frames(), 3u);
  EXPECT_EQ((*source)->info().pixel_bits, kBits);
  EXPECT_EQ((*source)->frame_name(1), "shot1");
  BatchFrame f;
  ASSERT_TRUE((*source)->read(2, f).ok());
  EXPECT_EQ(f.codes, frame_codes(2));

  auto sink = open_batch_sink(path("planes"), **source, {});
  ASSERT_TRUE(sink.ok()) << sink.message();
  auto d = demosaicer("bilinear");
  BatchRunOptions ro;
  ro.max_frames = 2;
  ASSERT_TRUE(run_batch(**source, **sink, *d, ro).ok());
  EXPECT_TRUE(fs::exists(path("planes/shot1/aolp.tiff")));
  EXPECT_FALSE(fs::exists(path("planes/shot2")));
  auto resumed = open_batch_sink(path("planes"), **source, {});
  ASSERT_TRUE(resumed.ok());
  EXPECT_EQ((*resumed)->frames_done(), 2u);
  auto r = run_batch(**source, **resumed, *d, {});
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->written, 1u);
  EXPECT_TRUE(r->finished);
  auto s0 = polar::read_float_tiff(path("planes/shot2/intensity.tiff"));
  ASSERT_TRUE(s0.ok()) << s0.message();
  polar::ImageF mosaic(kWidth, kHeight);
  for (std::size_t k = 0; k < f.codes.size(); ++k)
    mosaic.data()[k] = float(f.codes[k]) * (1.0f / 4095.0f); // as polard's decoder (core/pixel_format.cpp)
  polar::PolarPlanes planes;
  ASSERT_TRUE(d->run(mosaic, {}, planes).ok());
  EXPECT_TRUE(std::equal(planes.s0.data(), planes.s0.data() + planes.s0.size(), s0->data()));
}

TEST_F(BatchDemosaicTest, StopRequestEndsAfterTheFramesInFlight) {
  const auto rec = make_recording();
  auto source = open_batch_source(rec, {});
  ASSERT_TRUE(source.ok());
  auto sink = open_batch_sink(path("out.h5"), **source, {});
  ASSERT_TRUE(sink.ok());
  auto d = demosaicer("bilinear");
  BatchRunOptions o;
  int polls = 0;
  o.stop_requested = [&polls] { return ++polls > 2; }; // two frames read, then stop
  auto r = run_batch(**source, **sink, *d, o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->written, 2u);
  EXPECT_TRUE(r->stopped);
  EXPECT_FALSE(r->finished);
  auto out = RecordingReader::open(path("out.h5"));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ((*out)->frames(), 2u);
  EXPECT_FALSE((*out)->complete());
}

TEST_F(BatchDemosaicTest, PlanesChooseWhatTheOutputHolds) {
  const auto rec = make_recording();
  auto source = open_batch_source(rec, {});
  ASSERT_TRUE(source.ok());
  auto planes = parse_batch_planes("dolp,s1");
  ASSERT_TRUE(planes.ok()) << planes.message();
  BatchSinkOptions so;
  so.planes = *planes;
  so.settings_text = batch_settings_text(rec, "bilinear", "", "fp32", 320, "", so.planes);
  EXPECT_NE(so.settings_text.find("planes = dolp s1\n"), std::string::npos) << so.settings_text;
  auto d = demosaicer("bilinear");
  for (const std::string output : {"out.h5", "out-dir"}) {
    auto sink = open_batch_sink(path(output), **source, so);
    ASSERT_TRUE(sink.ok()) << sink.message();
    ASSERT_TRUE(run_batch(**source, **sink, *d, {}).ok());
  }
  auto out = RecordingReader::open(path("out.h5"));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ((*out)->info().planes, (std::vector<std::string>{"dolp", "s1"}));
  polar::ImageF mosaic(kWidth, kHeight);
  const auto codes = frame_codes(4);
  for (std::size_t k = 0; k < codes.size(); ++k)
    mosaic.data()[k] = float(codes[k]) * (1.0f / 4095.0f);
  polar::PolarPlanes expected;
  ASSERT_TRUE(d->run(mosaic, frame_record(4).phase, expected).ok());
  std::vector<float> plane;
  ASSERT_TRUE((*out)->read_plane(4, "s1", plane).ok());
  EXPECT_TRUE(std::equal(plane.begin(), plane.end(), expected.s1.data()));
  EXPECT_FALSE((*out)->read_plane(4, "aolp", plane).ok());
  EXPECT_TRUE(fs::exists(path("out-dir/frame000005/s1.tiff")));
  EXPECT_TRUE(fs::exists(path("out-dir/frame000005/dolp.tiff")));
  EXPECT_FALSE(fs::exists(path("out-dir/frame000005/intensity.tiff")));

  auto s0 = parse_batch_planes("s0");
  ASSERT_TRUE(s0.ok());
  EXPECT_EQ(*s0, std::vector<std::string>{"s0"});
  for (const char *bad : {"", "s0,", "s3", "aolp,aolp", "s0;dolp"}) {
    auto r = parse_batch_planes(bad);
    EXPECT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("--planes '" + std::string(bad) + "'"), std::string::npos) << r.message();
  }
}

// Frame `index` demosaiced in memory with `method` and its confidence planes computed by
// compute_confidence at `gain_db`, as polard would for the frame.
polar::PolarPlanes confidence_in_memory(const std::vector<std::uint16_t> &codes, polar::MosaicPhase phase,
                                        const std::string &method, double gain_db,
                                        const polar::ConfidenceSettings &settings = {}) {
  polar::ImageF mosaic(kWidth, kHeight);
  for (std::size_t k = 0; k < codes.size(); ++k)
    mosaic.data()[k] = float(codes[k]) * (1.0f / 4095.0f);
  polar::DemosaicSettings s;
  s.method = method;
  auto d = polar::make_demosaicer(s, polar::kernels::select_kernel_set());
  EXPECT_TRUE(d.ok()) << d.message();
  polar::PolarPlanes planes;
  EXPECT_TRUE((*d)->run(mosaic, phase, planes).ok());
  const polar::ConfidenceInputs in{&mosaic, gain_db, kBits};
  EXPECT_TRUE(polar::compute_confidence(in, settings, polar::confidence_calibration(method), planes).ok());
  return planes;
}

TEST_F(BatchDemosaicTest, ConfidencePlanesEqualComputeConfidenceAtEachFramesGain) {
  const auto rec = make_recording("rec.h5", flagged_codes);
  BatchCommand command;
  command.input = rec;
  command.output = path("out.h5");
  command.settings.method = "bilinear";
  command.planes = "s0,validity,aolp_sigma";
  command.progress_every = 1000;
  ASSERT_EQ(run_batch_command(command), 0);

  // The reader accepts /planes/validity only as 1-byte unsigned integers (is_u8_plane).
  auto out = RecordingReader::open(path("out.h5"));
  ASSERT_TRUE(out.ok()) << out.message();
  EXPECT_EQ((*out)->info().planes, (std::vector<std::string>{"s0", "validity", "aolp_sigma"}));
  EXPECT_NE((*out)->info().config.find("confidence gain_db = each frame's\n"), std::string::npos)
      << (*out)->info().config;
  ASSERT_EQ((*out)->frames(), std::uint64_t(kFrames));
  std::vector<float> validity, sigma;
  std::uint8_t bits_seen = 0;
  for (int i = 0; i < kFrames; ++i) {
    // frame_record's gain is 1.5 dB: the /frames row's, not the --gain-db default of 0.
    const auto expected = confidence_in_memory(flagged_codes(i), frame_record(i).phase, "bilinear", 1.5);
    ASSERT_TRUE((*out)->read_plane(std::uint64_t(i), "validity", validity).ok());
    ASSERT_TRUE((*out)->read_plane(std::uint64_t(i), "aolp_sigma", sigma).ok());
    ASSERT_EQ(validity.size(), expected.validity.size());
    ASSERT_EQ(sigma.size(), expected.aolp_sigma.size());
    EXPECT_TRUE(std::equal(validity.begin(), validity.end(), expected.validity.data(),
                           [](float stored, std::uint8_t bits) { return stored == float(bits); }))
        << "validity of frame " << i;
    EXPECT_TRUE(std::equal(sigma.begin(), sigma.end(), expected.aolp_sigma.data())) << "aolp_sigma of frame " << i;
    for (std::size_t k = 0; k < expected.validity.size(); ++k)
      bits_seen |= expected.validity.data()[k];
    // At 0 dB the sigma differs: the gain really is the frame's.
    const auto at_zero = confidence_in_memory(flagged_codes(i), frame_record(i).phase, "bilinear", 0.0);
    EXPECT_FALSE(std::equal(sigma.begin(), sigma.end(), at_zero.aolp_sigma.data())) << "frame " << i;
  }
  EXPECT_EQ(bits_seen, polar::kValiditySaturated | polar::kValidityDark | polar::kValidityUnpolarised);
}

TEST_F(BatchDemosaicTest, ConfidenceIntoADirectoryAtTheGivenGainAndResumeChecksItsSettings) {
  const auto rec = make_recording("rec.h5", flagged_codes);
  BatchCommand command;
  command.input = rec;
  command.output = path("planes");
  command.settings.method = "bicubic";
  command.planes = "aolp_sigma,validity";
  command.progress_every = 1000;
  DemosaicConfidence confidence;
  confidence.gain_db = 6.0;
  confidence.settings.sensor = {9000.0, 3.0};
  confidence.calibration = polar::confidence_calibration("bicubic");
  command.confidence = confidence;
  ASSERT_EQ(run_batch_command(command), 0);
  for (int i = 0; i < kFrames; ++i) {
    const auto expected =
        confidence_in_memory(flagged_codes(i), frame_record(i).phase, "bicubic", 6.0, confidence.settings);
    const std::string frame = path("planes/frame00000" + std::to_string(i + 1));
    EXPECT_FALSE(fs::exists(frame + "/intensity.tiff"));
    const cv::Mat bits = cv::imread(frame + "/validity.png", cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(bits.empty()) << frame;
    ASSERT_EQ(bits.type(), CV_8UC1);
    ASSERT_EQ(std::size_t(bits.total()), expected.validity.size());
    EXPECT_TRUE(std::equal(bits.datastart, bits.dataend, expected.validity.data())) << frame;
    auto sigma = polar::read_float_tiff(frame + "/aolp_sigma.tiff");
    ASSERT_TRUE(sigma.ok()) << sigma.message();
    ASSERT_EQ(sigma->size(), expected.aolp_sigma.size());
    EXPECT_TRUE(std::equal(sigma->data(), sigma->data() + sigma->size(), expected.aolp_sigma.data())) << frame;
  }

  // OUT.h5: two frames at 6 dB, then a rerun at another gain or full well is refused.
  command.output = path("out.h5");
  command.max_frames = 2;
  ASSERT_EQ(run_batch_command(command), 0);
  for (auto change : {+[](DemosaicConfidence &c) { c.gain_db.reset(); },
                      +[](DemosaicConfidence &c) { c.settings.sensor.full_well_electrons = 10500.0; }}) {
    BatchCommand other = command;
    change(*other.confidence);
    other.max_frames = 0;
    ::testing::internal::CaptureStderr();
    EXPECT_EQ(run_batch_command(other), 1);
    const std::string refused = ::testing::internal::GetCapturedStderr();
    EXPECT_NE(refused.find("other settings"), std::string::npos) << refused;
    EXPECT_NE(refused.find("--overwrite"), std::string::npos) << refused;
  }
  command.max_frames = 0;
  ASSERT_EQ(run_batch_command(command), 0); // the same settings resume
  auto out = RecordingReader::open(path("out.h5"));
  ASSERT_TRUE(out.ok());
  EXPECT_TRUE((*out)->complete());
  EXPECT_EQ((*out)->frames(), std::uint64_t(kFrames));
}

TEST(BatchPlanes, ConfidencePlaneNamesAreAcceptedAndRefusalsListThem) {
  auto both = parse_batch_planes("s0,validity,aolp_sigma");
  ASSERT_TRUE(both.ok()) << both.message();
  EXPECT_EQ(*both, (std::vector<std::string>{"s0", "validity", "aolp_sigma"}));
  EXPECT_TRUE(is_confidence_plane("validity"));
  EXPECT_TRUE(is_confidence_plane("aolp_sigma"));
  EXPECT_FALSE(is_confidence_plane("aolp"));
  for (const char *bad : {"sigma", "s0,valid", "validity,validity"}) {
    auto r = parse_batch_planes(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find("--planes '" + std::string(bad) + "'"), std::string::npos) << r.message();
  }
  auto unknown = parse_batch_planes("sigma");
  EXPECT_NE(unknown.message().find("accepted: s0, s1, s2, aolp, dolp, validity, aolp_sigma"), std::string::npos)
      << unknown.message();
}

TEST(BatchProgressText, BarLineAndDurations) {
  BatchProgress p;
  p.done = 45;
  p.total = 100;
  p.this_run = 40;
  p.elapsed_s = 10;
  EXPECT_EQ(progress_line(p), "45/100 frames, 4.0 fps, ETA 0:14");
  EXPECT_EQ(progress_bar(p, 20), "[#########...........]  45/100 frames  4.0 fps  ETA 0:14");
  EXPECT_EQ(duration_text(3723), "1:02:03");
  EXPECT_EQ(duration_text(59.6), "1:00");
  EXPECT_EQ(duration_text(-1), "-");
  p.this_run = 0;
  EXPECT_EQ(progress_line(p), "45/100 frames, 0.0 fps, ETA -");

  std::ostringstream out;
  ProgressReporter plain(out, false, 2);
  for (std::uint64_t i = 1; i <= 5; ++i) {
    p.done = p.this_run = i;
    p.total = 5;
    plain.update(p);
  }
  plain.finish();
  const std::string lines = out.str();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 3) << lines; // frames 2, 4 and the last
}

} // namespace
} // namespace polarctl
