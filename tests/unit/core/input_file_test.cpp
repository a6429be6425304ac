// InputFile: how configs, model files and images from outside are opened and read.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

#include "core/input_file.h"

namespace polar {
namespace {

class InputFileTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) / ("input_file_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string &name, const std::string &text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::filesystem::path dir_;
};

TEST_F(InputFileTest, ReadsARegularFileWhole) {
  const std::string text(100000, 'x'); // more than one read chunk
  auto file = InputFile::open(write("a.txt", text), "config file");
  ASSERT_TRUE(file.ok()) << file.message();
  auto bytes = file->read_all(text.size());
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  EXPECT_EQ(std::string(bytes->begin(), bytes->end()), text);
  EXPECT_EQ(file->name(), "config file '" + (dir_ / "a.txt").string() + "'");
}

TEST_F(InputFileTest, AFileOverTheCapIsRefusedByName) {
  const std::string path = write("big.bin", std::string(11, 'x'));
  auto file = InputFile::open(path, "model file");
  ASSERT_TRUE(file.ok());
  auto bytes = file->read_all(10);
  ASSERT_FALSE(bytes.ok());
  EXPECT_EQ(bytes.message(), "model file '" + path + "' is larger than the limit of 10 bytes");
}

TEST_F(InputFileTest, AFileWhoseSizeTheKernelDoesNotKnowIsReadToItsEnd) {
  auto file = InputFile::open("/proc/self/status", "status file"); // st_size is 0
  ASSERT_TRUE(file.ok()) << file.message();
  auto bytes = file->read_all(1 << 20);
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  EXPECT_NE(std::string(bytes->begin(), bytes->end()).find("Pid:"), std::string::npos);
}

TEST_F(InputFileTest, WhatIsNotARegularFileIsRefusedByWhatItIs) {
  auto dir = InputFile::open(dir_.string(), "image");
  ASSERT_FALSE(dir.ok());
  EXPECT_EQ(dir.message(), "image '" + dir_.string() + "' is a directory; accepted: a regular file");

  auto device = InputFile::open("/dev/null", "image");
  ASSERT_FALSE(device.ok());
  EXPECT_EQ(device.message(), "image '/dev/null' is a character device; accepted: a regular file");

  // A FIFO with no writer: the open must not wait for one.
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  auto f = InputFile::open(fifo, "config file");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.message(), "config file '" + fifo + "' is a FIFO; accepted: a regular file");
}

TEST_F(InputFileTest, AFileThatCannotBeOpenedSaysWhy) {
  const std::string missing = (dir_ / "missing").string();
  auto file = InputFile::open(missing, "model file");
  ASSERT_FALSE(file.ok());
  EXPECT_EQ(file.message(), "cannot open model file '" + missing + "': No such file or directory");
}

TEST_F(InputFileTest, MovingHandsTheDescriptorOver) {
  auto opened = InputFile::open(write("m.txt", "abc"), "config file");
  ASSERT_TRUE(opened.ok());
  InputFile moved = std::move(*opened);
  EXPECT_GE(moved.fd(), 0);
  auto bytes = moved.read_all(3);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ(bytes->size(), 3u);
}

} // namespace
} // namespace polar
