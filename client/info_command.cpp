// polarctl info REC.h5: what a recording holds (recording::RecordingReader), as text or JSON.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include "commands.h"
#include "option_parser.h"
#include "recorded_frame.h"
#include "recording/recording_file.h"

namespace polarctl {

namespace rec = polar::recording;

namespace {

struct Summary {
  std::uint64_t frames = 0, first_sequence = 0, last_sequence = 0;
  double duration_s = 0, fps = 0;
  std::map<rec::LossCause, std::uint64_t> lost_by_cause;
  std::uintmax_t file_bytes = 0;
  double ratio = 0; // uncompressed bytes of the frames / the file's size
};

std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

} // namespace

int info_command(Args args) {
  OptionParser p("polarctl info REC.h5 [--json]",
                 "Summarises a polard recording (docs/recording.md): camera, pixel format, size,\n"
                 "frames, duration and rate (from the host timestamps), losses by cause, whether it\n"
                 "was completed, compression and ratio (the frames' uncompressed bytes over the file's\n"
                 "size), planes. A recording whose writer was killed shows its complete frames.");
  p.add_flag("json", "one JSON object instead of text");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (p.positional().size() != 1)
    return p.usage_error(p.positional().empty() ? "REC.h5 is required" : "one recording at a time");
  const std::string path = p.positional().front();
  auto reader = rec::RecordingReader::open(path);
  if (!reader) {
    std::cerr << "polarctl info: " << reader.message() << "\n";
    return 1;
  }
  const rec::RecordingReader &r = **reader;
  const rec::RecordingInfo &info = r.info();
  Summary s;
  s.frames = r.frames();
  if (s.frames > 0) {
    auto first = r.record(0), last = r.record(s.frames - 1);
    if (!first || !last) {
      std::cerr << "polarctl info: " << (first ? last.message() : first.message()) << "\n";
      return 1;
    }
    s.first_sequence = first->sequence;
    s.last_sequence = last->sequence;
    if (last->host_timestamp_ns > first->host_timestamp_ns) {
      s.duration_s = double(last->host_timestamp_ns - first->host_timestamp_ns) * 1e-9;
      s.fps = double(s.frames - 1) / s.duration_s;
    }
  }
  for (const rec::LossRecord &l : r.losses())
    s.lost_by_cause[l.cause] += l.count;
  std::error_code ec;
  s.file_bytes = std::filesystem::file_size(path, ec);
  const double raw = double(s.frames) * info.width * info.height * (2.0 + 4.0 * double(info.planes.size()));
  s.ratio = s.file_bytes > 0 ? raw / double(s.file_bytes) : 0;

  std::string planes;
  for (const std::string &name : info.planes)
    planes += (planes.empty() ? "" : ", ") + name;
  const rec::LossCause causes[] = {rec::LossCause::WriterQueueFull, rec::LossCause::SequenceGap,
                                   rec::LossCause::SourceRestarted};
  if (p.has("json")) {
    std::ostringstream out;
    out << "{\"path\": " << json_string(path) << ", \"source\": " << json_string(info.source)
        << ", \"created_utc\": " << json_string(info.created_utc) << ", \"camera_vendor\": "
        << json_string(info.camera_vendor) << ", \"camera_model\": " << json_string(info.camera_model)
        << ", \"camera_serial\": " << json_string(info.camera_serial) << ", \"pixel_format\": "
        << json_string(info.pixel_format) << ", \"pixel_bits\": " << info.pixel_bits << ", \"width\": " << info.width
        << ", \"height\": " << info.height << ", \"frames\": " << s.frames << ", \"first_sequence\": " << s.first_sequence
        << ", \"last_sequence\": " << s.last_sequence << ", \"duration_s\": " << fixed(s.duration_s, 6)
        << ", \"fps\": " << fixed(s.fps, 3) << ", \"frames_lost\": " << r.frames_lost() << ", \"lost_by_cause\": {";
    for (std::size_t i = 0; i < std::size(causes); ++i)
      out << (i ? ", " : "") << "\"" << rec::loss_cause_name(causes[i]) << "\": " << s.lost_by_cause[causes[i]];
    out << "}, \"complete\": " << (r.complete() ? "true" : "false") << ", \"compression\": "
        << json_string(info.compression.name()) << ", \"file_bytes\": " << s.file_bytes
        << ", \"ratio\": " << fixed(s.ratio, 3) << ", \"planes\": [";
    for (std::size_t i = 0; i < info.planes.size(); ++i)
      out << (i ? ", " : "") << json_string(info.planes[i]);
    out << "]}\n";
    std::cout << out.str();
    return 0;
  }
  std::cout << path << ": polard recording (" << info.source << ", " << info.created_utc << ")\n"
            << "  camera       " << info.camera_vendor << " " << info.camera_model << " (serial "
            << info.camera_serial << ")\n"
            << "  format       " << info.pixel_format << ", " << info.pixel_bits << " bits, " << info.width << "x"
            << info.height << "\n"
            << "  frames       " << s.frames << " (sequence " << s.first_sequence << ".." << s.last_sequence << ")"
            << (r.complete() ? "" : ", incomplete (the writer stopped before closing it)") << "\n"
            << "  duration     " << fixed(s.duration_s, 3) << " s, " << fixed(s.fps, 2) << " fps\n"
            << "  lost         " << r.frames_lost();
  for (const rec::LossCause c : causes)
    std::cout << ", " << rec::loss_cause_name(c) << " " << s.lost_by_cause[c];
  std::cout << "\n  compression  " << info.compression.name() << ", ratio " << fixed(s.ratio, 2) << " ("
            << fixed(double(s.file_bytes) / 1e6, 1) << " MB on disk)\n"
            << "  planes       " << (planes.empty() ? "none" : planes) << "\n";
  return 0;
}

} // namespace polarctl
