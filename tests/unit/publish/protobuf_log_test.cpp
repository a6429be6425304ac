// A control request with invalid UTF-8 in a string field makes libprotobuf log a line
// before the parse fails; with route_protobuf_log() that line goes through our logger at
// debug level, so clients cannot flood stderr/the journal at the default level.
#include <gtest/gtest.h>
#include <string>

#include "core/log.h"
#include "polar/v1/control.pb.h"
#include "publish/protobuf_log.h"

namespace polar {
namespace {

// A Request whose `client` string (field 2, length-delimited) is not UTF-8.
std::string request_with_invalid_utf8() {
  v1::Request r;
  r.set_client("abc");
  std::string bytes;
  r.SerializeToString(&bytes);
  const auto at = bytes.find("abc");
  EXPECT_NE(at, std::string::npos);
  bytes[at + 1] = char(0xC3); // a lead byte followed by 'c' (not a continuation byte)
  return bytes;
}

std::string parse_and_capture_stderr(const std::string &bytes, bool &parsed) {
  testing::internal::CaptureStderr();
  v1::Request r;
  parsed = r.ParseFromString(bytes);
  return testing::internal::GetCapturedStderr();
}

TEST(ProtobufLog, ClientProvokedParseDiagnosticsOnlyAtDebugLevel) {
  publish::route_protobuf_log();
  const std::string bytes = request_with_invalid_utf8();
  const LogLevel saved = log_level();

  set_log_level(LogLevel::Info);
  bool parsed = true;
  EXPECT_EQ(parse_and_capture_stderr(bytes, parsed), "");
  EXPECT_FALSE(parsed) << "proto3 string fields must be valid UTF-8";

  set_log_level(LogLevel::Debug);
  const std::string debug = parse_and_capture_stderr(bytes, parsed);
  EXPECT_NE(debug.find("protobuf"), std::string::npos) << debug;
  EXPECT_NE(debug.find("UTF-8"), std::string::npos) << debug;
  set_log_level(saved);
}

} // namespace
} // namespace polar
