#pragma once
// Helpers shared by the lcd scene's unit tests: a fresh directory per test, and screen
// files and images written the way the acquisition tool's simulated display writes them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace polar::scene::test {

// An empty directory named after the running test (removed first if a run left it).
inline std::filesystem::path fresh_directory() {
  const auto *info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  for (char &c : name)
    if (c == '/')
      c = '_';
  const auto dir = std::filesystem::path(::testing::TempDir()) /
                   ("lcd-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_text(const std::filesystem::path &path, const std::string &text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::string read_text(const std::filesystem::path &path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// screen.txt through screen.txt.tmp and a rename, as the acquisition tool's writer does (tests/fake-camera/README.md).
inline void write_screen(const std::filesystem::path &dir, std::uint64_t version, const std::string &image,
                         const std::string &homography) {
  write_text(dir / "screen.txt.tmp", "polard-lcd-screen 1\nversion " + std::to_string(version) + "\nimage " + image +
                                         "\nhomography " + homography + "\n");
  std::filesystem::rename(dir / "screen.txt.tmp", dir / "screen.txt");
}

inline void write_png(const std::filesystem::path &path, const cv::Mat &image) {
  ASSERT_TRUE(cv::imwrite(path.string(), image)) << path;
}

} // namespace polar::scene::test
