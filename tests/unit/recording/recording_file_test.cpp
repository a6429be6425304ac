#include "recording/recording_file.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "recording/hdf5_handle.h"
#include "recording/mosaic_chunk.h"

namespace polar::recording {
namespace {

namespace fs = std::filesystem;

class RecordingFileTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("polar-recording-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string &name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

RecordingInfo small_info(std::vector<std::string> planes = {}) {
  RecordingInfo info;
  info.source = "recording_file_test";
  info.camera_serial = "FAKE-1";
  info.camera_vendor = "polard";
  info.camera_model = "fake";
  info.pixel_format = "Mono12p";
  info.pixel_bits = 12;
  info.width = 6;
  info.height = 4;
  info.config = "[camera]\nserial = FAKE-1\n";
  info.planes = std::move(planes);
  return info;
}

std::vector<std::uint16_t> frame_codes(const RecordingInfo &info, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dist(0, (1 << info.pixel_bits) - 1);
  std::vector<std::uint16_t> codes(std::size_t(info.width) * info.height);
  for (auto &c : codes)
    c = std::uint16_t(dist(rng));
  return codes;
}

FrameRecord frame_record(std::uint64_t i) {
  FrameRecord r;
  r.frame_id = 100 + i;
  r.sequence = 1 + i;
  r.session = 7;
  r.timestamp_ns = 1'000'000'000ull * i + 5;
  r.host_timestamp_ns = 1'700'000'000'000'000'000ull + 41'666'667ull * i;
  r.exposure_us = 5000.5;
  r.gain_db = 1.25;
  r.phase = MosaicPhase{std::uint8_t(i & 1), 1};
  r.lost_before = i == 2 ? 3 : 0;
  return r;
}

void write_frames(RecordingWriter &w, const RecordingInfo &info, std::uint64_t from, std::uint64_t to) {
  for (std::uint64_t i = from; i < to; ++i) {
    const auto codes = frame_codes(info, std::uint32_t(i));
    std::vector<std::vector<float>> planes;
    std::vector<std::span<const float>> views;
    for (std::size_t p = 0; p < info.planes.size(); ++p) {
      planes.emplace_back(codes.size());
      for (std::size_t k = 0; k < codes.size(); ++k)
        planes.back()[k] = float(codes[k]) * 0.5f + float(p);
    }
    for (const auto &p : planes)
      views.emplace_back(p);
    ASSERT_TRUE(w.append(frame_record(i), codes, views).ok());
  }
}

void expect_frames(const RecordingReader &r, std::uint64_t count) {
  ASSERT_EQ(r.frames(), count);
  std::vector<std::uint16_t> codes;
  std::vector<float> plane;
  for (std::uint64_t i = 0; i < count; ++i) {
    auto rec = r.record(i);
    ASSERT_TRUE(rec.ok()) << rec.message();
    const FrameRecord want = frame_record(i);
    EXPECT_EQ(rec->frame_id, want.frame_id);
    EXPECT_EQ(rec->sequence, want.sequence);
    EXPECT_EQ(rec->session, want.session);
    EXPECT_EQ(rec->timestamp_ns, want.timestamp_ns);
    EXPECT_EQ(rec->host_timestamp_ns, want.host_timestamp_ns);
    EXPECT_EQ(rec->exposure_us, want.exposure_us);
    EXPECT_EQ(rec->gain_db, want.gain_db);
    EXPECT_EQ(rec->phase, want.phase);
    EXPECT_EQ(rec->lost_before, want.lost_before);
    ASSERT_TRUE(r.read_codes(i, codes).ok());
    EXPECT_EQ(codes, frame_codes(r.info(), std::uint32_t(i))) << "frame " << i;
    for (std::size_t p = 0; p < r.info().planes.size(); ++p) {
      ASSERT_TRUE(r.read_plane(i, r.info().planes[p], plane).ok());
      for (std::size_t k = 0; k < codes.size(); ++k)
        ASSERT_EQ(plane[k], float(codes[k]) * 0.5f + float(p));
    }
  }
}

TEST_F(RecordingFileTest, RoundTripKeepsEveryFieldCodeAndPlane) {
  for (const char *compression : {"none", "deflate:1", "shuffle-deflate:6"}) {
    SCOPED_TRACE(compression);
    RecordingInfo info = small_info({"s0", "aolp"});
    info.compression = *Compression::parse(compression);
    const std::string file = path(std::string("rec-") + compression + ".h5");
    auto w = RecordingWriter::create(file, info);
    ASSERT_TRUE(w.ok()) << w.message();
    write_frames(**w, info, 0, 5);
    ASSERT_TRUE((*w)->add_loss({2, 3, LossCause::SequenceGap}).ok());
    ASSERT_TRUE((*w)->add_loss({4, 1, LossCause::WriterQueueFull}).ok());
    EXPECT_EQ((*w)->frames(), 5u);
    EXPECT_EQ((*w)->frames_lost(), 4u);
    ASSERT_TRUE((*w)->close(true).ok());
    EXPECT_FALSE((*w)->close(true).ok());
    EXPECT_FALSE((*w)->append(frame_record(5), frame_codes(info, 5)).ok());

    auto r = RecordingReader::open(file);
    ASSERT_TRUE(r.ok()) << r.message();
    const RecordingInfo &got = (*r)->info();
    EXPECT_EQ(got.source, info.source);
    EXPECT_FALSE(got.created_utc.empty());
    EXPECT_EQ(got.camera_serial, info.camera_serial);
    EXPECT_EQ(got.camera_vendor, info.camera_vendor);
    EXPECT_EQ(got.camera_model, info.camera_model);
    EXPECT_EQ(got.pixel_format, info.pixel_format);
    EXPECT_EQ(got.pixel_bits, 12);
    EXPECT_EQ(got.width, 6);
    EXPECT_EQ(got.height, 4);
    EXPECT_EQ(got.config, info.config);
    EXPECT_EQ(got.compression.name(), info.compression.name());
    EXPECT_EQ(got.planes, info.planes);
    EXPECT_TRUE((*r)->complete());
    EXPECT_EQ((*r)->frames_lost(), 4u);
    const auto losses = (*r)->losses();
    ASSERT_EQ(losses.size(), 2u);
    EXPECT_EQ(losses[0].after_sequence, 2u);
    EXPECT_EQ(losses[0].count, 3u);
    EXPECT_EQ(losses[0].cause, LossCause::SequenceGap);
    EXPECT_EQ(losses[1].cause, LossCause::WriterQueueFull);
    expect_frames(**r, 5);
    EXPECT_FALSE((*r)->record(5).ok());
    std::vector<std::uint16_t> codes;
    EXPECT_FALSE((*r)->read_codes(5, codes).ok());
    std::vector<float> plane;
    Status no_plane = (*r)->read_plane(0, "dolp", plane);
    ASSERT_FALSE(no_plane.ok());
    EXPECT_NE(no_plane.message().find("no plane 'dolp'; its planes: s0,aolp"), std::string::npos) << no_plane.message();
  }
}

TEST_F(RecordingFileTest, AnOpenWritersFramesAreReadableAndUnclosedIsIncomplete) {
  const RecordingInfo info = small_info();
  const std::string file = path("open.h5");
  {
    auto w = RecordingWriter::create(file, info);
    ASSERT_TRUE(w.ok()) << w.message();
    write_frames(**w, info, 0, 3);
    auto r = RecordingReader::open(file);
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_FALSE((*r)->complete());
    expect_frames(**r, 3);
  }
  auto r = RecordingReader::open(file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_FALSE((*r)->complete());
  expect_frames(**r, 3);
}

TEST_F(RecordingFileTest, CreateRefusesAnExistingFileAndBadInfoNamingTheField) {
  const std::string file = path("exists.h5");
  std::ofstream(file) << "x";
  auto exists = RecordingWriter::create(file, small_info());
  ASSERT_FALSE(exists.ok());
  EXPECT_NE(exists.message().find("already exists"), std::string::npos) << exists.message();

  struct Case {
    void (*edit)(RecordingInfo &);
    const char *message;
  } cases[] = {
      {[](RecordingInfo &i) { i.width = 0; }, "width and height must be in 1..65536"},
      {[](RecordingInfo &i) { i.height = 70000; }, "width and height must be in 1..65536"},
      {[](RecordingInfo &i) { i.pixel_bits = 11; }, "pixel_bits 11 is invalid; accepted: 8, 10, 12, 16"},
      {[](RecordingInfo &i) { i.pixel_bits = 16; }, "pixel_bits 16 does not match pixel_format Mono12p (12 bits)"},
      {[](RecordingInfo &i) { i.pixel_format.clear(); }, "pixel_format is empty"},
      {[](RecordingInfo &i) { i.planes = {"S0"}; }, "plane name 'S0' is invalid; accepted: [a-z0-9_]+"},
      {[](RecordingInfo &i) { i.planes = {"s0", "s0"}; }, "plane name 's0' is listed twice"},
  };
  for (const Case &c : cases) {
    RecordingInfo info = small_info();
    c.edit(info);
    auto w = RecordingWriter::create(path("bad.h5"), info);
    ASSERT_FALSE(w.ok()) << c.message;
    EXPECT_NE(w.message().find(c.message), std::string::npos) << w.message();
    EXPECT_FALSE(fs::exists(path("bad.h5")));
  }
}

TEST_F(RecordingFileTest, AppendRefusesWrongSizesAndCodesAboveTheRange) {
  const RecordingInfo info = small_info({"s0"});
  auto w = RecordingWriter::create(path("append.h5"), info);
  ASSERT_TRUE(w.ok()) << w.message();
  std::vector<std::uint16_t> codes = frame_codes(info, 1);
  std::vector<float> plane(codes.size());
  const std::span<const float> views[] = {plane};
  Status no_planes = (*w)->append(frame_record(0), codes);
  ASSERT_FALSE(no_planes.ok());
  EXPECT_NE(no_planes.message().find("has 0 planes; the recording has 1 (s0)"), std::string::npos)
      << no_planes.message();
  std::vector<std::uint16_t> short_codes(codes.begin(), codes.end() - 1);
  Status short_frame = (*w)->append(frame_record(0), short_codes, views);
  ASSERT_FALSE(short_frame.ok());
  EXPECT_NE(short_frame.message().find("has 23 codes; the recording's 6x4 needs 24"), std::string::npos)
      << short_frame.message();
  codes[3] = 4096;
  Status above = (*w)->append(frame_record(0), codes, views);
  ASSERT_FALSE(above.ok());
  EXPECT_NE(above.message().find("code 4096 above 4095"), std::string::npos) << above.message();
  EXPECT_EQ((*w)->frames(), 0u);
}

TEST_F(RecordingFileTest, PreEncodedChunksReadBackThroughHdf5sFilters) {
  for (const char *compression : {"deflate:1", "deflate:9", "shuffle-deflate:1", "shuffle-deflate:5"}) {
    SCOPED_TRACE(compression);
    RecordingInfo info = small_info({"s0"});
    info.compression = *Compression::parse(compression);
    const std::string file = path(std::string("chunk-") + compression + ".h5");
    auto w = RecordingWriter::create(file, info);
    ASSERT_TRUE(w.ok()) << w.message();
    EXPECT_EQ((*w)->info().compression.name(), info.compression.name());
    for (std::uint64_t i = 0; i < 4; ++i) {
      const auto codes = frame_codes(info, std::uint32_t(i));
      std::vector<std::uint8_t> chunk;
      ASSERT_TRUE(encode_mosaic_chunk(info.compression, codes, 4095, chunk).ok());
      std::vector<float> plane(codes.size());
      for (std::size_t k = 0; k < codes.size(); ++k)
        plane[k] = float(codes[k]) * 0.5f;
      const std::span<const float> planes[] = {plane};
      ASSERT_TRUE((*w)->append_chunk(frame_record(i), chunk, planes).ok());
    }
    ASSERT_TRUE((*w)->close(true).ok());
    auto r = RecordingReader::open(file);
    ASSERT_TRUE(r.ok()) << r.message();
    expect_frames(**r, 4);
  }
  auto none = RecordingWriter::create(path("none.h5"), small_info());
  ASSERT_TRUE(none.ok());
  const std::uint8_t byte = 0;
  Status refused = (*none)->append_chunk(frame_record(0), std::span<const std::uint8_t>(&byte, 1));
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("has compression none"), std::string::npos) << refused.message();
  std::vector<std::uint8_t> chunk;
  EXPECT_FALSE(encode_mosaic_chunk(Compression{}, frame_codes(small_info(), 0), 4095, chunk).ok());
}

TEST_F(RecordingFileTest, ResumeCutsBackToCompleteFramesAndAppends) {
  const RecordingInfo info = small_info({"s0"});
  const std::string file = path("resume.h5");
  {
    auto w = RecordingWriter::create(file, info);
    ASSERT_TRUE(w.ok()) << w.message();
    write_frames(**w, info, 0, 3);
    ASSERT_TRUE((*w)->add_loss({1, 2, LossCause::SequenceGap}).ok());
    ASSERT_TRUE((*w)->close(false).ok());
  }
  {
    // A partial frame, as a writer killed after /mosaic's row: the mosaic is one frame ahead.
    Hdf5Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    Hdf5Handle ds(H5Dopen2(f.get(), "mosaic", H5P_DEFAULT), H5Dclose);
    const hsize_t dims[3] = {4, 4, 6};
    ASSERT_GE(H5Dset_extent(ds.get(), dims), 0);
  }
  auto before = RecordingReader::open(file);
  ASSERT_TRUE(before.ok()) << before.message();
  EXPECT_EQ((*before)->frames(), 3u);
  before->reset();

  RecordingInfo changed = info;
  changed.width = 8;
  auto differs = RecordingWriter::resume(file, changed);
  ASSERT_FALSE(differs.ok());
  EXPECT_NE(differs.message().find("size differs: the file has '6x4', given '8x4'"), std::string::npos)
      << differs.message();
  changed = info;
  changed.planes = {};
  differs = RecordingWriter::resume(file, changed);
  ASSERT_FALSE(differs.ok());
  EXPECT_NE(differs.message().find("planes differs"), std::string::npos) << differs.message();

  auto w = RecordingWriter::resume(file, info);
  ASSERT_TRUE(w.ok()) << w.message();
  EXPECT_EQ((*w)->frames(), 3u);
  EXPECT_EQ((*w)->frames_lost(), 2u);
  write_frames(**w, info, 3, 6);
  ASSERT_TRUE((*w)->close(true).ok());

  auto r = RecordingReader::open(file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE((*r)->complete());
  EXPECT_EQ((*r)->frames_lost(), 2u);
  EXPECT_EQ((*r)->losses().size(), 1u);
  expect_frames(**r, 6);

  auto complete = RecordingWriter::resume(file, info);
  ASSERT_FALSE(complete.ok());
  EXPECT_NE(complete.message().find("is complete; it cannot be resumed"), std::string::npos) << complete.message();
}

// ---- hostile files -------------------------------------------------------------------

// Writes a good closed recording, then lets `edit` damage it through the HDF5 API.
class HostileFileTest : public RecordingFileTest {
protected:
  std::string damaged(void (*edit)(hid_t file)) {
    const std::string file = path("hostile-" + std::to_string(count_++) + ".h5");
    const RecordingInfo info = small_info({"s0"});
    auto w = RecordingWriter::create(file, info);
    EXPECT_TRUE(w.ok()) << w.message();
    write_frames(**w, info, 0, 2);
    EXPECT_TRUE((*w)->close(true).ok());
    Hdf5Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    edit(f.get());
    return file;
  }
  void expect_refused(const std::string &file, const std::string &message) {
    auto r = RecordingReader::open(file);
    ASSERT_FALSE(r.ok()) << "expected: " << message;
    EXPECT_NE(r.message().find(message), std::string::npos) << r.message();
  }
  int count_ = 0;
};

void replace_int_attribute(hid_t file, const char *name, hid_t type, std::int64_t value) {
  H5Adelete(file, name);
  Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Hdf5Handle attr(H5Acreate2(file, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(attr.get(), H5T_NATIVE_INT64, &value);
}

void replace_dataset(hid_t file, const char *name, hid_t type, std::vector<hsize_t> dims) {
  H5Ldelete(file, name, H5P_DEFAULT);
  Hdf5Handle space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
  Hdf5Handle ds(H5Dcreate2(file, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
}

TEST_F(HostileFileTest, MissingOrWrongAttributesAreNamed) {
  expect_refused(damaged([](hid_t f) { H5Adelete(f, "polard_format"); }),
                 "not a polard recording: the attribute 'polard_format' is missing");
  expect_refused(damaged([](hid_t f) { H5Adelete(f, "width"); }), "the attribute 'width' is missing");
  expect_refused(damaged([](hid_t f) { replace_int_attribute(f, "polard_format_version", H5T_STD_I32LE, 2); }),
                 "recording format version 2 is not supported");
  expect_refused(damaged([](hid_t f) { replace_int_attribute(f, "pixel_bits", H5T_STD_I32LE, 13); }),
                 "pixel_bits 13 is invalid");
  expect_refused(damaged([](hid_t f) { replace_int_attribute(f, "width", H5T_STD_I64LE, 1ll << 40); }),
                 "the attribute 'width' is 1099511627776, outside 0..65536");
  expect_refused(damaged([](hid_t f) {
                   replace_int_attribute(f, "height", H5T_STD_I32LE, 65536);
                   replace_int_attribute(f, "width", H5T_STD_I32LE, 65536);
                 }),
                 "recording size 65536x65536 is too large: at most 268435456 pixels a frame");
  expect_refused(damaged([](hid_t f) { replace_int_attribute(f, "complete", H5T_STD_U8LE, 7); }),
                 "the attribute 'complete' is 7; accepted: 0, 1");
  expect_refused(damaged([](hid_t f) {
                   replace_int_attribute(f, "camera_serial", H5T_STD_I32LE, 5);
                 }),
                 "the attribute 'camera_serial' must be a string");
  expect_refused(damaged([](hid_t f) {
                   H5Adelete(f, "compression");
                   Hdf5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
                   H5Tset_size(type.get(), 4);
                   Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose);
                   Hdf5Handle a(H5Acreate2(f, "compression", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
                   H5Awrite(a.get(), type.get(), "lz4!");
                 }),
                 "the attribute 'compression': compression 'lz4!' is not known");
}

TEST_F(HostileFileTest, WrongDatasetsAreNamed) {
  expect_refused(damaged([](hid_t f) { H5Ldelete(f, "mosaic", H5P_DEFAULT); }), "/mosaic is missing");
  expect_refused(damaged([](hid_t f) { replace_dataset(f, "mosaic", H5T_STD_I32LE, {2, 4, 6}); }),
                 "/mosaic must hold unsigned integers of 2 bytes");
  expect_refused(damaged([](hid_t f) { replace_dataset(f, "mosaic", H5T_STD_U16LE, {2, 4, 7}); }),
                 "/mosaic is 4x7 per frame (height x width); the attributes say 4x6");
  expect_refused(damaged([](hid_t f) { replace_dataset(f, "mosaic", H5T_STD_U16LE, {2, 24}); }),
                 "/mosaic has 2 dimensions, expected 3");
  expect_refused(damaged([](hid_t f) { replace_dataset(f, "frames", H5T_STD_U64LE, {2}); }),
                 "/frames is not a compound dataset");
  expect_refused(damaged([](hid_t f) {
                   Hdf5Handle type(H5Tcreate(H5T_COMPOUND, 8), H5Tclose);
                   H5Tinsert(type.get(), "frame_id", 0, H5T_STD_U64LE);
                   replace_dataset(f, "frames", type.get(), {2});
                 }),
                 "/frames has no field 'sequence'");
  expect_refused(damaged([](hid_t f) {
                   Hdf5Handle type(H5Tcreate(H5T_COMPOUND, 17), H5Tclose);
                   H5Tinsert(type.get(), "after_sequence", 0, H5T_STD_U64LE);
                   H5Tinsert(type.get(), "count", 8, H5T_IEEE_F64LE);
                   H5Tinsert(type.get(), "cause", 16, H5T_STD_U8LE);
                   replace_dataset(f, "losses", type.get(), {2});
                 }),
                 "/losses field 'count' has the wrong type; expected unsigned integer of 8 bytes");
  expect_refused(damaged([](hid_t f) { H5Ldelete(f, "planes/s0", H5P_DEFAULT); }), "/planes/s0 is missing");
  expect_refused(damaged([](hid_t f) { replace_dataset(f, "planes/s0", H5T_IEEE_F64LE, {2, 4, 6}); }),
                 "/planes/s0 must hold floats of 4 bytes");
}

TEST_F(HostileFileTest, BadRowsAndCodesAreNamedOnRead) {
  const std::string file = damaged([](hid_t f) {
    // A code above 4095 in frame 1 and a loss with an unknown cause.
    Hdf5Handle ds(H5Dopen2(f, "mosaic", H5P_DEFAULT), H5Dclose);
    std::vector<std::uint16_t> codes(24, 5000);
    Hdf5Handle space(H5Dget_space(ds.get()), H5Sclose);
    const hsize_t start[3] = {1, 0, 0}, count[3] = {1, 4, 6};
    H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
    Hdf5Handle memory(H5Screate_simple(3, count, nullptr), H5Sclose);
    H5Dwrite(ds.get(), H5T_NATIVE_UINT16, memory.get(), space.get(), H5P_DEFAULT, codes.data());
  });
  auto r = RecordingReader::open(file);
  ASSERT_TRUE(r.ok()) << r.message();
  std::vector<std::uint16_t> codes;
  EXPECT_TRUE((*r)->read_codes(0, codes).ok());
  Status above = (*r)->read_codes(1, codes);
  ASSERT_FALSE(above.ok());
  EXPECT_NE(above.message().find("/mosaic frame 1 has code 5000 above 4095"), std::string::npos) << above.message();

  struct Row {
    std::uint64_t after, count;
    std::uint8_t cause;
  };
  expect_refused(damaged([](hid_t f) {
                   Hdf5Handle type(H5Tcreate(H5T_COMPOUND, sizeof(Row)), H5Tclose);
                   H5Tinsert(type.get(), "after_sequence", offsetof(Row, after), H5T_NATIVE_UINT64);
                   H5Tinsert(type.get(), "count", offsetof(Row, count), H5T_NATIVE_UINT64);
                   H5Tinsert(type.get(), "cause", offsetof(Row, cause), H5T_NATIVE_UINT8);
                   replace_dataset(f, "losses", type.get(), {1});
                   Hdf5Handle ds(H5Dopen2(f, "losses", H5P_DEFAULT), H5Dclose);
                   const Row row{1, 1, 9};
                   H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &row);
                 }),
                 "/losses row 0 has cause 9; accepted: 1 (writer_queue_full)");
}

TEST_F(HostileFileTest, NotHdf5AndTruncatedFilesAreRefused) {
  std::ofstream(path("text.h5")) << "not hdf5 at all\n";
  expect_refused(path("text.h5"), "is not an HDF5 file");
  expect_refused(path("missing.h5"), "does not exist or is not a file");

  const std::string file = damaged([](hid_t) {});
  const auto size = fs::file_size(file);
  for (const std::uintmax_t keep : {std::uintmax_t(0), std::uintmax_t(100), size / 2, size - 1}) {
    const std::string cut = path("cut-" + std::to_string(keep) + ".h5");
    fs::copy_file(file, cut);
    fs::resize_file(cut, keep);
    auto r = RecordingReader::open(cut);
    EXPECT_FALSE(r.ok()) << "kept " << keep << " of " << size << " bytes";
  }
}

} // namespace
} // namespace polar::recording
