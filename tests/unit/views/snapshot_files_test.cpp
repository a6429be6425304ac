// The files of one snapshot: their names and order, each decodes to what went in, and
// metadata.json is the header as JSON.
#include <gtest/gtest.h>

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "views/preview_images.h"
#include "views/snapshot_files.h"

namespace polar::views {
namespace {

std::vector<std::string> names_of(const EncodedFiles &files) {
  std::vector<std::string> names;
  for (const auto &[name, bytes] : files)
    names.push_back(name);
  return names;
}

const std::vector<std::uint8_t> &file(const EncodedFiles &files, const std::string &name) {
  for (const auto &[n, bytes] : files)
    if (n == name)
      return bytes;
  static const std::vector<std::uint8_t> none;
  ADD_FAILURE() << "no " << name;
  return none;
}

SnapshotImages full_snapshot(int w, int h) {
  std::mt19937 rng(18);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  SnapshotImages s;
  s.header.set_camera_serial("SIM-0001");
  s.header.set_frame_id(4242);
  s.header.set_pixel_format("PolarizedMono12p");
  s.header.mutable_roi()->set_width(std::uint32_t(w));
  s.header.mutable_roi()->set_height(std::uint32_t(h));
  s.planes.resize(w, h);
  for (ImageF *p : {&s.planes.s0, &s.planes.s1, &s.planes.s2, &s.planes.aolp, &s.planes.dolp})
    for (auto &v : p->span())
      v = u(rng);
  ImageU16 codes(w, h);
  std::uint16_t c = 0;
  for (auto &v : codes.span())
    v = std::uint16_t(c++ * 37u % 4096u);
  s.raw_codes = std::move(codes);
  return s;
}

TEST(SnapshotFiles, EveryFileInOrder) {
  const SnapshotImages s = full_snapshot(40, 30);
  auto files = snapshot_files(s);
  ASSERT_TRUE(files.ok()) << files.message();
  EXPECT_EQ(names_of(*files), (std::vector<std::string>{"raw.png", "intensity.tiff", "aolp.tiff", "dolp.tiff",
                                                         "s1.tiff", "s2.tiff", "intensity.png", "aolp.png",
                                                         "dolp.png", "composite.png", "metadata.json"}));
}

TEST(SnapshotFiles, RawPngHoldsTheSensorCodes) {
  const SnapshotImages s = full_snapshot(40, 30);
  auto files = snapshot_files(s);
  ASSERT_TRUE(files.ok()) << files.message();
  const cv::Mat raw = cv::imdecode(file(*files, "raw.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  ASSERT_EQ(raw.cols, 40);
  ASSERT_EQ(raw.rows, 30);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x)
      ASSERT_EQ(raw.at<std::uint16_t>(y, x), s.raw_codes->at(x, y)) << x << "," << y;
}

TEST(SnapshotFiles, TiffsHoldTheFloatPlanes) {
  const SnapshotImages s = full_snapshot(40, 30);
  auto files = snapshot_files(s);
  ASSERT_TRUE(files.ok()) << files.message();
  for (const auto &[name, plane] : {std::pair<const char *, const ImageF *>{"intensity.tiff", &s.planes.s0},
                                    {"aolp.tiff", &s.planes.aolp},
                                    {"dolp.tiff", &s.planes.dolp},
                                    {"s1.tiff", &s.planes.s1},
                                    {"s2.tiff", &s.planes.s2}}) {
    const cv::Mat m = cv::imdecode(file(*files, name), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(m.type(), CV_32FC1) << name;
    ASSERT_EQ(m.cols, 40) << name;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 40; ++x)
        ASSERT_EQ(m.at<float>(y, x), plane->at(x, y)) << name << " " << x << "," << y;
  }
}

TEST(SnapshotFiles, PreviewsAreTheViewsPngs) {
  const SnapshotImages s = full_snapshot(40, 30);
  auto files = snapshot_files(s);
  auto previews = encode_previews(s.planes);
  ASSERT_TRUE(files.ok() && previews.ok());
  for (const auto &[name, bytes] : *previews)
    EXPECT_EQ(file(*files, name), bytes) << name;
}

TEST(SnapshotFiles, MetadataJsonIsTheHeader) {
  const SnapshotImages s = full_snapshot(8, 6);
  auto files = snapshot_files(s);
  ASSERT_TRUE(files.ok()) << files.message();
  const auto &bytes = file(*files, "metadata.json");
  const std::string json(bytes.begin(), bytes.end());
  EXPECT_NE(json.find("\"camera_serial\": \"SIM-0001\""), std::string::npos) << json; // .proto field names
  v1::FrameHeader parsed;
  auto status = google::protobuf::util::JsonStringToMessage(json, &parsed);
  ASSERT_TRUE(status.ok()) << json;
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(parsed, s.header)) << json;
}

TEST(SnapshotFiles, AbsentPlanesHaveNoFiles) {
  SnapshotImages s = full_snapshot(16, 12);
  s.raw_codes.reset();
  s.planes.dolp = ImageF();
  s.planes.s1 = ImageF();
  s.planes.s2 = ImageF();
  auto files = snapshot_files(s);
  ASSERT_TRUE(files.ok()) << files.message();
  // No dolp: no previews, which need s0, aolp and dolp.
  EXPECT_EQ(names_of(*files), (std::vector<std::string>{"intensity.tiff", "aolp.tiff", "metadata.json"}));

  SnapshotImages only_header;
  only_header.header.set_frame_id(1);
  auto just_metadata = snapshot_files(only_header);
  ASSERT_TRUE(just_metadata.ok()) << just_metadata.message();
  EXPECT_EQ(names_of(*just_metadata), std::vector<std::string>{"metadata.json"});
}

TEST(SnapshotFiles, PlanesOfDifferentSizesAreRefusedNamingThePlane) {
  SnapshotImages s = full_snapshot(16, 12);
  s.planes.dolp = ImageF(8, 12, 0.5f);
  auto files = snapshot_files(s);
  ASSERT_FALSE(files.ok());
  EXPECT_NE(files.message().find("dolp is 8x12"), std::string::npos) << files.message();
}

} // namespace
} // namespace polar::views
