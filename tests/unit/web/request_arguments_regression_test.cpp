// Inputs web_query_fuzz found (docs/fuzzing.md), kept in fuzz/corpus/web_query_fuzz/regression-*
// and read from there; the smoke runs of scripts/test.sh replay the same files.
#include <fstream>
#include <gtest/gtest.h>
#include <iterator>
#include <string>

#include "web/request_arguments.h"

namespace polar::web {
namespace {

// A web_query_fuzz input's query: what follows the first newline.
std::string fuzz_query(const std::string &name) {
  std::ifstream in(std::string(POLAR_SOURCE_DIR) + "/fuzz/corpus/web_query_fuzz/" + name, std::ios::binary);
  const std::string input((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto newline = input.find('\n');
  EXPECT_NE(newline, std::string::npos) << name << " is missing or has no query line";
  return newline == std::string::npos ? std::string() : input.substr(newline + 1);
}

// x=-0000...0&y=34: std::from_chars reads a minus sign, so "-0" passed as pixel 0 although
// a coordinate is documented as digits only.
TEST(RequestArgumentsRegression, ANegativeZeroIsNotAPixel) {
  auto query = decode_query(fuzz_query("regression-negative-zero-pixel").c_str());
  ASSERT_TRUE(query.ok()) << query.message();
  auto pixel = pixel_arguments(*query);
  ASSERT_FALSE(pixel.ok()) << "accepted x = " << pixel->x;
  EXPECT_EQ(pixel.message().rfind("x = '-0", 0), 0u) << pixel.message();
  EXPECT_NE(pixel.message().find("is not a pixel: a whole number from 0"), std::string::npos) << pixel.message();
}

} // namespace
} // namespace polar::web
