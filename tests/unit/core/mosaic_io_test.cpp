#include "core/mosaic_io.h"

#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

namespace polar {
namespace {

class MosaicIo : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("polar-mosaic-io-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string &name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(MosaicIo, Reads8BitPngNormalised) {
  cv::Mat m(4, 6, CV_8UC1);
  for (int i = 0; i < 24; ++i)
    m.data[i] = std::uint8_t(i * 10);
  ASSERT_TRUE(cv::imwrite(path("m.png"), m));
  auto r = read_mosaic_file(path("m.png"));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->width(), 6);
  EXPECT_EQ(r->height(), 4);
  EXPECT_FLOAT_EQ(r->at(5, 3), 230.0f / 255.0f);
}

TEST_F(MosaicIo, Reads16BitWithDeclaredBits) {
  cv::Mat m(2, 2, CV_16UC1, cv::Scalar(4095));
  ASSERT_TRUE(cv::imwrite(path("m.png"), m));
  auto full = read_mosaic_file(path("m.png"));
  ASSERT_TRUE(full.ok());
  EXPECT_FLOAT_EQ(full->at(0, 0), 4095.0f / 65535.0f);
  auto twelve = read_mosaic_file(path("m.png"), {.bits = 12});
  ASSERT_TRUE(twelve.ok());
  EXPECT_FLOAT_EQ(twelve->at(1, 1), 1.0f);
  auto ten = read_mosaic_file(path("m.png"), {.bits = 10});
  ASSERT_FALSE(ten.ok());
  EXPECT_NE(ten.message().find("more than 10 bits"), std::string::npos) << ten.message();
}

TEST_F(MosaicIo, FloatTiffRoundTrip) {
  ImageF p(6, 4);
  for (int i = 0; i < 24; ++i)
    p.data()[i] = float(i) * 0.125f - 1.0f;
  ASSERT_TRUE(write_float_tiff(path("p.tiff"), p).ok());
  auto r = read_float_tiff(path("p.tiff"));
  ASSERT_TRUE(r.ok()) << r.message();
  for (int i = 0; i < 24; ++i)
    EXPECT_EQ(r->data()[i], p.data()[i]);
  auto as_mosaic = read_mosaic_file(path("p.tiff"));
  ASSERT_TRUE(as_mosaic.ok());
  EXPECT_EQ(as_mosaic->at(5, 3), p.at(5, 3));
}

TEST_F(MosaicIo, RejectsBadFilesWithReasons) {
  auto missing = read_mosaic_file(path("nope.png"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("cannot open image"), std::string::npos) << missing.message();
  EXPECT_NE(missing.message().find("No such file or directory"), std::string::npos);

  std::ofstream(path("junk.png")) << "this is not a png";
  auto junk = read_mosaic_file(path("junk.png"));
  ASSERT_FALSE(junk.ok());
  EXPECT_NE(junk.message().find("not an image"), std::string::npos) << junk.message();

  ASSERT_TRUE(cv::imwrite(path("colour.png"), cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3))));
  auto colour = read_mosaic_file(path("colour.png"));
  ASSERT_FALSE(colour.ok());
  EXPECT_NE(colour.message().find("3 channels"), std::string::npos);

  ASSERT_TRUE(cv::imwrite(path("odd.png"), cv::Mat(3, 4, CV_8UC1, cv::Scalar(0))));
  auto odd = read_mosaic_file(path("odd.png"));
  ASSERT_FALSE(odd.ok());
  EXPECT_NE(odd.message().find("even width and height"), std::string::npos);

  ASSERT_TRUE(write_float_tiff(path("p.tiff"), ImageF(2, 2, 0.0f)).ok());
  auto not_float = read_float_tiff(path("colour.png"));
  ASSERT_FALSE(not_float.ok());
}

} // namespace
} // namespace polar
