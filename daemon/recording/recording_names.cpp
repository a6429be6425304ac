// The names recording files use for their compression, loss causes and uint8 planes.
#include <charconv>

#include "recording/recording_file.h"

namespace polar::recording {

namespace {

constexpr const char *kAcceptedCompression = "none, deflate, deflate:N, shuffle-deflate or shuffle-deflate:N (N 1..9)";

} // namespace

Result<Compression> Compression::parse(const std::string &text) {
  Compression c;
  std::string kind = text;
  const auto colon = text.find(':');
  if (colon != std::string::npos) {
    kind = text.substr(0, colon);
    const std::string level = text.substr(colon + 1);
    int value = 0;
    const auto [end, ec] = std::from_chars(level.data(), level.data() + level.size(), value);
    if (ec != std::errc() || end != level.data() + level.size() || value < 1 || value > 9)
      return Status::error("compression '" + text + "': the level must be 1..9; accepted: " + kAcceptedCompression);
    c.level = value;
  }
  if (kind == "none" && colon == std::string::npos)
    c.kind = Kind::None;
  else if (kind == "deflate")
    c.kind = Kind::Deflate;
  else if (kind == "shuffle-deflate")
    c.kind = Kind::ShuffleDeflate;
  else
    return Status::error("compression '" + text + "' is not known; accepted: " + kAcceptedCompression);
  return c;
}

std::string Compression::name() const {
  switch (kind) {
  case Kind::None:
    return "none";
  case Kind::Deflate:
    return "deflate:" + std::to_string(level);
  case Kind::ShuffleDeflate:
    return "shuffle-deflate:" + std::to_string(level);
  }
  return "none";
}

const char *loss_cause_name(LossCause cause) {
  switch (cause) {
  case LossCause::WriterQueueFull:
    return "writer_queue_full";
  case LossCause::SequenceGap:
    return "sequence_gap";
  case LossCause::SourceRestarted:
    return "source_restarted";
  }
  return "unknown";
}

bool is_u8_plane(const std::string &name) { return name == "validity"; }

} // namespace polar::recording
