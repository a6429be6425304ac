// polar-record-writer-bench: the recording writer's ceiling on this machine and disk, without a
// camera: full-resolution frames of the fake camera's scene (rendered once, as sensor codes)
// appended with RecordingWriter as fast as it goes, per compression, noiseless (the fake
// camera's default) and with sensor noise (what a real camera's frames compress like).
// Prints per-frame append ms p50/p99, MB/s of sensor codes, the file's ratio and the frame rate
// the writer sustains, side by side with the rate asked for; for a compression also through
// FrameRecorder, its chunks compressed on --encoders threads ("xN" rows: ms is the writer's part
// only, max fps the whole pipeline's). bench/record/README.md.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/pixel_format.h"
#include "core/sensor_codes.h"
#include "recording/frame_recorder.h"
#include "recording/recording_file.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace {

namespace fs = std::filesystem;
using namespace polar;

struct Options {
  int width = 2448, height = 2048, frames = 48, distinct = 4, encoders = 0;
  double fps = 24;
  std::string dir = fs::temp_directory_path().string();
  std::vector<std::string> compressions = {"none", "deflate:1", "shuffle-deflate:1"};
};

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

int usage() {
  std::fprintf(stderr, "usage: polar-record-writer-bench [--frames N] [--width W --height H] [--fps F] [--dir DIR]\n"
                       "                                 [--compression C[,C...]] [--encoders N]\n");
  return 2;
}

} // namespace

int main(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc)
      return usage();
    const std::string v = argv[++i];
    if (a == "--frames")
      o.frames = std::max(1, std::atoi(v.c_str()));
    else if (a == "--width")
      o.width = std::atoi(v.c_str());
    else if (a == "--height")
      o.height = std::atoi(v.c_str());
    else if (a == "--fps")
      o.fps = std::atof(v.c_str());
    else if (a == "--encoders")
      o.encoders = std::atoi(v.c_str());
    else if (a == "--dir")
      o.dir = v;
    else if (a == "--compression") {
      o.compressions.clear();
      for (std::size_t s = 0; s <= v.size();) {
        const std::size_t e = std::min(v.find(',', s), v.size());
        o.compressions.push_back(v.substr(s, e - s));
        s = e + 1;
      }
    } else
      return usage();
  }
  auto scene = scene::make_scene({.name = "spheres", .seed = 0});
  const PixelFormatInfo &format = **find_pixel_format("Mono12p");
  if (!scene) {
    std::fprintf(stderr, "%s\n", scene.message().c_str());
    return 1;
  }
  const double mb_per_frame = double(o.width) * o.height * 2 / 1e6;
  std::printf("polar-record-writer-bench: %dx%d Mono12p, %d frames per run (%d distinct), %.1f MB of codes a frame;\n"
              "%.0f fps needs %.1f MB/s; files in %s\n\n",
              o.width, o.height, o.frames, o.distinct, mb_per_frame, o.fps, mb_per_frame * o.fps, o.dir.c_str());
  std::printf("%-8s %-20s %9s %9s %9s %8s %11s %s\n", "frames", "compression", "ms p50", "ms p99", "MB/s", "ratio",
              "max fps", "vs asked");
  for (const bool noise : {false, true}) {
    // The fake camera's own path: render, encode to Mono12p bytes, decode to codes.
    std::vector<std::vector<std::uint16_t>> frames;
    scene::Exposure exposure;
    if (noise)
      exposure.noise = scene::NoiseModel{};
    for (int f = 0; f < o.distinct; ++f) {
      ImageF mosaic;
      std::vector<std::uint8_t> bytes;
      std::vector<std::uint16_t> codes;
      if (Status s = scene::render_frame(**scene, std::uint64_t(f), scene::SensorRegion{0, 0, o.width, o.height},
                                         exposure, mosaic, nullptr, 2);
          !s) {
        std::fprintf(stderr, "%s\n", s.message().c_str());
        return 1;
      }
      encode_mosaic(format, mosaic, bytes);
      if (Status s = decode_codes(format, bytes, o.width, o.height, codes); !s)
        return 1;
      frames.push_back(std::move(codes));
    }
    for (const std::string &name : o.compressions) {
      auto compression = recording::Compression::parse(name);
      if (!compression) {
        std::fprintf(stderr, "%s\n", compression.message().c_str());
        return 2;
      }
      recording::RecordingInfo info;
      info.source = "polar-record-writer-bench";
      info.pixel_format = "Mono12p";
      info.pixel_bits = 12;
      info.width = o.width;
      info.height = o.height;
      info.compression = *compression;
      const std::string path = o.dir + "/polar-record-writer-bench-" + std::to_string(::getpid()) + ".h5";
      // Through RecordingWriter on this thread, then (compressed) through FrameRecorder's encoders.
      for (const bool recorder : {false, true}) {
        if (recorder && compression->kind == recording::Compression::Kind::None)
          continue;
        fs::remove(path);
        auto writer = recording::RecordingWriter::create(path, info);
        if (!writer) {
          std::fprintf(stderr, "%s\n", writer.message().c_str());
          return 1;
        }
        std::vector<double> ms;
        int encoders = 0;
        const auto start = std::chrono::steady_clock::now();
        if (!recorder) {
          for (int i = 0; i < o.frames; ++i) {
            recording::FrameRecord r;
            r.sequence = std::uint64_t(i) + 1;
            const auto t0 = std::chrono::steady_clock::now();
            if (Status s = (*writer)->append(r, frames[std::size_t(i % o.distinct)]); !s) {
              std::fprintf(stderr, "%s\n", s.message().c_str());
              return 1;
            }
            ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
          }
          if (Status s = (*writer)->close(true); !s) {
            std::fprintf(stderr, "%s\n", s.message().c_str());
            return 1;
          }
        } else {
          // A queue as deep as the run: nothing is dropped, the pipeline's rate is measured.
          auto rec = recording::FrameRecorder::start(std::move(*writer), std::size_t(o.frames), o.encoders);
          encoders = rec->stats().encoders;
          for (int i = 0; i < o.frames; ++i) {
            recording::FrameRecord r;
            r.sequence = std::uint64_t(i) + 1;
            rec->offer(r, frames[std::size_t(i % o.distinct)]);
          }
          if (Status s = rec->finish(true); !s) {
            std::fprintf(stderr, "%s\n", s.message().c_str());
            return 1;
          }
          const auto stats = rec->stats();
          ms = {stats.write_ms_median, stats.write_ms_p99};
        }
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double ratio = mb_per_frame * o.frames * 1e6 / double(fs::file_size(path));
        fs::remove(path);
        const double max_fps = o.frames / seconds;
        const std::string label = compression->name() + (recorder ? " x" + std::to_string(encoders) : "");
        std::printf("%-8s %-20s %9.1f %9.1f %9.0f %8.2f %11.1f %.2fx %s\n", noise ? "noisy" : "clean",
                    label.c_str(), recorder ? ms[0] : percentile(ms, 0.5), recorder ? ms[1] : percentile(ms, 0.99),
                    mb_per_frame * o.frames / seconds, ratio, max_fps, max_fps / o.fps,
                    max_fps >= o.fps ? "keeps up" : "DISK/CPU-BOUND: loses frames at this rate");
        std::fflush(stdout);
      }
    }
  }
  std::printf("\n(page cache included: the writer does not fsync; 'max fps' is frames / wall time of the run)\n");
  return 0;
}
