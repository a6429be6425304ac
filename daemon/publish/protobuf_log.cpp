#include "publish/protobuf_log.h"

#include <google/protobuf/stubs/logging.h>
#include <string>

#include "core/log.h"

namespace polar::publish {

namespace {

void handle(google::protobuf::LogLevel level, const char *filename, int line, const std::string &message) {
  const std::string text = message + " (" + filename + ":" + std::to_string(line) + ")";
  switch (level) {
  case google::protobuf::LOGLEVEL_INFO:
  case google::protobuf::LOGLEVEL_WARNING:
  case google::protobuf::LOGLEVEL_ERROR: // e.g. invalid UTF-8 in a parsed string: client input
    log_debug("protobuf", text);
    break;
  case google::protobuf::LOGLEVEL_FATAL: log_error("protobuf", text); break;
  }
}

} // namespace

void route_protobuf_log() { google::protobuf::SetLogHandler(&handle); }

} // namespace polar::publish
