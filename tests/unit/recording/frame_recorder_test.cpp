#include "recording/frame_recorder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace polar::recording {
namespace {

namespace fs = std::filesystem;

class FrameRecorderTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("polar-recorder-test-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    info_.source = "frame_recorder_test";
    info_.pixel_format = "Mono8";
    info_.pixel_bits = 8;
    info_.width = 5;
    info_.height = 3;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<FrameRecorder> start(std::size_t queue) {
    auto w = RecordingWriter::create(file(), info_);
    EXPECT_TRUE(w.ok()) << w.message();
    return FrameRecorder::start(std::move(*w), queue);
  }
  std::string file() const { return (dir_ / "rec.h5").string(); }
  static std::vector<std::uint16_t> codes(std::uint64_t sequence) {
    std::vector<std::uint16_t> c(15);
    for (std::size_t i = 0; i < c.size(); ++i)
      c[i] = std::uint16_t((sequence * 31 + i * 7) % 256);
    return c;
  }
  static FrameRecord record(std::uint64_t sequence) {
    FrameRecord r;
    r.sequence = sequence;
    r.frame_id = sequence + 1000;
    return r;
  }

  fs::path dir_;
  RecordingInfo info_;
};

TEST_F(FrameRecorderTest, EveryOfferedFrameIsWrittenInOrder) {
  auto recorder = start(4);
  for (std::uint64_t s = 1; s <= 40; ++s) {
    std::vector<std::uint16_t> c = recorder->spare_codes();
    c = codes(s);
    // A full queue here would be a loss; wait for room instead (this test wants every frame).
    while (recorder->stats().queue_depth >= 4)
      std::this_thread::yield();
    ASSERT_TRUE(recorder->offer(record(s), std::move(c)));
  }
  ASSERT_TRUE(recorder->finish(true).ok());
  const auto stats = recorder->stats();
  EXPECT_EQ(stats.written, 40u);
  EXPECT_EQ(stats.lost, 0u);
  EXPECT_EQ(stats.bytes, 40u * 15 * 2);
  EXPECT_EQ(stats.capacity, 4u);
  EXPECT_TRUE(stats.first_error.empty());
  EXPECT_GE(stats.write_ms_p99, stats.write_ms_median);

  auto r = RecordingReader::open(file());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE((*r)->complete());
  ASSERT_EQ((*r)->frames(), 40u);
  std::vector<std::uint16_t> got;
  for (std::uint64_t i = 0; i < 40; ++i) {
    ASSERT_TRUE((*r)->read_codes(i, got).ok());
    EXPECT_EQ(got, codes(i + 1));
    EXPECT_EQ((*r)->record(i)->sequence, i + 1);
  }
}

// Compressed: chunks encoded on several threads, written in order, read back through HDF5's
// own filters (so the encoding is exactly what the filter pipeline stores).
TEST_F(FrameRecorderTest, CompressedFramesAreEncodedSideBySideAndWrittenInOrder) {
  for (const char *compression : {"deflate:1", "shuffle-deflate:3"}) {
    SCOPED_TRACE(compression);
    fs::remove(file());
    info_.compression = *Compression::parse(compression);
    auto w = RecordingWriter::create(file(), info_);
    ASSERT_TRUE(w.ok()) << w.message();
    auto recorder = FrameRecorder::start(std::move(*w), 64, 3);
    EXPECT_EQ(recorder->stats().encoders, 3);
    for (std::uint64_t s = 1; s <= 50; ++s)
      ASSERT_TRUE(recorder->offer(record(s), codes(s)));
    ASSERT_TRUE(recorder->finish(true).ok());
    EXPECT_EQ(recorder->stats().written, 50u);
    auto r = RecordingReader::open(file());
    ASSERT_TRUE(r.ok()) << r.message();
    ASSERT_EQ((*r)->frames(), 50u);
    std::vector<std::uint16_t> got;
    for (std::uint64_t i = 0; i < 50; ++i) {
      ASSERT_TRUE((*r)->read_codes(i, got).ok());
      EXPECT_EQ(got, codes(i + 1)) << "frame " << i;
      EXPECT_EQ((*r)->record(i)->sequence, i + 1);
    }
  }
}

TEST_F(FrameRecorderTest, ACompressedFrameWithABadCodeStopsRecording) {
  info_.compression = *Compression::parse("shuffle-deflate:1");
  info_.pixel_format = "Mono12";
  info_.pixel_bits = 12;
  auto w = RecordingWriter::create(file(), info_);
  ASSERT_TRUE(w.ok()) << w.message();
  auto recorder = FrameRecorder::start(std::move(*w), 8, 2);
  ASSERT_TRUE(recorder->offer(record(1), codes(1)));
  std::vector<std::uint16_t> bad = codes(2);
  bad[4] = 4096;
  ASSERT_TRUE(recorder->offer(record(2), std::move(bad)));
  Status finished = recorder->finish(true);
  ASSERT_FALSE(finished.ok());
  EXPECT_NE(finished.message().find("frame 2: code 4096 above 4095"), std::string::npos) << finished.message();
  auto r = RecordingReader::open(file());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ((*r)->frames(), 1u);
  EXPECT_FALSE((*r)->complete());
}

TEST_F(FrameRecorderTest, AFullQueueDropsCountsAndWritesTheLoss) {
  auto recorder = start(2);
  recorder->set_paused(true);
  EXPECT_TRUE(recorder->offer(record(1), codes(1)));
  EXPECT_TRUE(recorder->offer(record(2), codes(2)));
  EXPECT_FALSE(recorder->offer(record(3), codes(3)));
  EXPECT_FALSE(recorder->offer(record(4), codes(4)));
  EXPECT_FALSE(recorder->offer(record(5), codes(5)));
  auto stats = recorder->stats();
  EXPECT_EQ(stats.queue_depth, 2u);
  EXPECT_EQ(stats.queue_full, 3u);
  EXPECT_EQ(stats.lost, 3u);
  recorder->set_paused(false);
  while (recorder->stats().queue_depth > 0)
    std::this_thread::yield();
  FrameRecord sixth = record(6);
  ASSERT_TRUE(recorder->offer(sixth, codes(6)));
  // An upstream gap the source saw: 7 and 8 never arrived.
  recorder->note_loss({6, 2, LossCause::SequenceGap});
  FrameRecord ninth = record(9);
  ninth.lost_before = 2;
  ASSERT_TRUE(recorder->offer(ninth, codes(9)));
  // Drops at the very end still get their row.
  recorder->set_paused(true);
  while (recorder->offer(record(10), codes(10))) {
  }
  ASSERT_TRUE(recorder->finish(true).ok());
  stats = recorder->stats();

  auto r = RecordingReader::open(file());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ((*r)->frames(), stats.written);
  EXPECT_EQ((*r)->frames_lost(), stats.lost);
  EXPECT_EQ((*r)->record(2)->sequence, 6u);
  EXPECT_EQ((*r)->record(2)->lost_before, 3u);
  EXPECT_EQ((*r)->record(3)->sequence, 9u);
  EXPECT_EQ((*r)->record(3)->lost_before, 2u);
  const auto losses = (*r)->losses();
  ASSERT_GE(losses.size(), 3u);
  EXPECT_EQ(losses[0].after_sequence, 2u);
  EXPECT_EQ(losses[0].count, 3u);
  EXPECT_EQ(losses[0].cause, LossCause::WriterQueueFull);
  EXPECT_EQ(losses[1].after_sequence, 6u);
  EXPECT_EQ(losses[1].count, 2u);
  EXPECT_EQ(losses[1].cause, LossCause::SequenceGap);
  EXPECT_EQ(losses.back().cause, LossCause::WriterQueueFull);
  std::uint64_t total = 0;
  for (const auto &l : losses)
    total += l.count;
  EXPECT_EQ(total, stats.lost);
}

TEST_F(FrameRecorderTest, AWriteErrorStopsRecordingAndIsReported) {
  auto recorder = start(4);
  ASSERT_TRUE(recorder->offer(record(1), codes(1)));
  ASSERT_TRUE(recorder->offer(record(2), std::vector<std::uint16_t>(3))); // wrong size: the write fails
  while (!recorder->stats().failed())
    std::this_thread::yield();
  EXPECT_FALSE(recorder->offer(record(3), codes(3)));
  Status finished = recorder->finish(true);
  ASSERT_FALSE(finished.ok());
  EXPECT_NE(finished.message().find("has 3 codes"), std::string::npos) << finished.message();
  EXPECT_EQ(recorder->finish(true).message(), finished.message());
  EXPECT_NE(recorder->stats().first_error.find("has 3 codes"), std::string::npos);

  auto r = RecordingReader::open(file());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE((*r)->complete());
  EXPECT_EQ((*r)->frames(), 1u);
}

TEST_F(FrameRecorderTest, DestroyingWithoutFinishLeavesAnIncompleteReadableFile) {
  {
    auto recorder = start(8);
    for (std::uint64_t s = 1; s <= 3; ++s)
      ASSERT_TRUE(recorder->offer(record(s), codes(s)));
  }
  auto r = RecordingReader::open(file());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE((*r)->complete());
  EXPECT_EQ((*r)->frames(), 3u);
}

} // namespace
} // namespace polar::recording
