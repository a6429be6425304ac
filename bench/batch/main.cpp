// Batch reprocessing against the engine in memory (issue 19: "within 10% of the engine's
// in-memory ms/frame"), side by side in one run on the same frames, model and threads:
//
//   in memory  the frames already normalised in memory, submitted to the FrameDemosaicer
//              with as many in flight as the batch keeps (client/batch_runner.h), planes
//              kept in memory: the engine's own throughput;
//   batch      polarctl demosaic's batch loop (run_batch: RecordingReader -> pool ->
//              RecordingWriter) from REC.h5 to OUT.h5 with planes s0, aolp, dolp.
//
// The in-memory pass runs before and after the batch (the machine may be shared); the ratio
// is against their mean.
//
//   polar-batch-bench [--frames N] [--width W --height H] [--threads T] [--precision fp32|bf16]
//                     [--model FILE.pfadn] [--dir DIR] [--compression C] [--distinct K]
//                     [--planes s0,aolp,dolp]
//
// Without --model the authors' camera model is imported from
// $POLAR_SHARED_DIR/models/PFADN_camera_model_14_11.h5 (default: ../shared beside the source
// tree, as bench/pfadn does); without either the bench says so and skips (exit 0).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <random>
#include <span>
#include <string>
#include <unistd.h>
#include <vector>

#include "batch_runner.h"
#include "batch_sink.h"
#include "batch_source.h"
#include "demosaic/demosaic_factory.h"
#include "demosaic/pfadn/model_file.h"
#include "kernels/kernel_set.h"
#include "model_import/keras_import.h"
#include "recording/recording_file.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Options {
  int frames = 100, width = 2448, height = 2048, threads = 0, distinct = 4, slots = 4;
  std::string precision = "fp32", model, dir, compression = "none", planes = "s0,aolp,dolp";
};

[[noreturn]] void usage(const char *message) {
  std::fprintf(stderr,
               "polar-batch-bench: %s\nusage: polar-batch-bench [--frames N] [--width W --height H] [--threads T] "
               "[--precision fp32|bf16] [--model FILE.pfadn] [--dir DIR] [--compression C] [--distinct K]\n",
               message);
  std::exit(2);
}

Options parse(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help") {
      std::printf("polar-batch-bench: batch ms/frame (REC.h5 -> OUT.h5) against the engine's in-memory ms/frame\n");
      std::exit(0);
    }
    if (i + 1 >= argc)
      usage(("missing value of " + a).c_str());
    const std::string v = argv[++i];
    auto number = [&](int lo, int hi) {
      char *end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (*end || n < lo || n > hi)
        usage((a + " '" + v + "' is not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]").c_str());
      return int(n);
    };
    if (a == "--frames")
      o.frames = number(1, 100000);
    else if (a == "--width")
      o.width = number(8, 16384);
    else if (a == "--height")
      o.height = number(8, 16384);
    else if (a == "--threads")
      o.threads = number(0, 256);
    else if (a == "--distinct")
      o.distinct = number(1, 64);
    else if (a == "--precision")
      o.precision = v;
    else if (a == "--model")
      o.model = v;
    else if (a == "--dir")
      o.dir = v;
    else if (a == "--compression")
      o.compression = v;
    else if (a == "--planes")
      o.planes = v;
    else
      usage(("unknown option " + a).c_str());
  }
  if (o.width % 2 || o.height % 2)
    usage("--width and --height must be even");
  return o;
}

// 12-bit codes with structure at several scales and a polarised pattern; one seed per frame.
std::vector<std::uint16_t> synthetic_codes(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float f1 = 0.004f + 0.004f * u(rng), f2 = 0.03f + 0.02f * u(rng), phase = 6.28f * u(rng);
  std::vector<std::uint16_t> codes(std::size_t(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float smooth = 0.45f + 0.25f * std::sin(f1 * float(x) + phase) * std::cos(f1 * float(y));
      const float texture = 0.1f * std::sin(f2 * float(x + 2 * y));
      const float edge = ((x / 97 + y / 61) % 2) ? 0.15f : 0.0f;
      const float filter = 0.05f * float((x & 1) + 2 * (y & 1));
      const float v = std::clamp(smooth + texture + edge + filter + 0.02f * (u(rng) - 0.5f), 0.0f, 1.0f);
      codes[std::size_t(y) * width + x] = std::uint16_t(std::lround(v * 4095.0f));
    }
  return codes;
}

// The engine's throughput with the frames in memory: `frames` submissions over `mosaics`
// (cycled), `slots` in flight, as the batch loop keeps them. Seconds of wall time.
// `out` (one PolarPlanes per slot) is kept across calls, as the batch keeps its slots: the
// first touch of fresh planes (page faults) is paid once, in the warm-up.
double in_memory_seconds(polar::FrameDemosaicer &d, const std::vector<polar::ImageF> &mosaics, int frames, int slots,
                         std::vector<polar::PolarPlanes> &out) {
  out.resize(static_cast<std::size_t>(slots));
  std::mutex m;
  std::condition_variable cv;
  int in_flight = 0, failed = 0;
  const auto start = Clock::now();
  for (int i = 0; i < frames; ++i) {
    {
      std::unique_lock lock(m);
      cv.wait(lock, [&] { return in_flight < slots; });
      ++in_flight;
    }
    d.submit(mosaics[std::size_t(i) % mosaics.size()], {}, out[std::size_t(i % slots)], [&](polar::Status s) {
      std::lock_guard lock(m);
      --in_flight;
      failed += !s.ok();
      cv.notify_all();
    });
  }
  std::unique_lock lock(m);
  cv.wait(lock, [&] { return in_flight == 0; });
  if (failed) {
    std::fprintf(stderr, "polar-batch-bench: %d in-memory frames failed\n", failed);
    std::exit(1);
  }
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

} // namespace

int main(int argc, char **argv) {
  const Options o = parse(argc, argv);
  const bool own_dir = o.dir.empty();
  const fs::path dir = own_dir ? fs::temp_directory_path() / ("polar-batch-bench-" + std::to_string(::getpid())) : fs::path(o.dir);
  fs::create_directories(dir);

  // The model: --model, else the authors' weights imported to a model file here.
  std::string model_path = o.model, origin = o.model;
  if (model_path.empty()) {
    const char *shared = std::getenv("POLAR_SHARED_DIR");
    const fs::path h5 = fs::path(shared && *shared ? shared : POLAR_SHARED_DIR) / "models" / "PFADN_camera_model_14_11.h5";
    if (!fs::exists(h5)) {
      std::printf("polar-batch-bench: skipped: no model (pass --model FILE.pfadn, or provide %s)\n", h5.c_str());
      if (own_dir)
        fs::remove_all(dir);
      return 0;
    }
    auto m = polar::pfadn::import_keras_h5(h5.string());
    if (!m.ok()) {
      std::fprintf(stderr, "polar-batch-bench: importing %s: %s\n", h5.c_str(), m.message().c_str());
      return 1;
    }
    model_path = (dir / "authors-camera.pfadn").string();
    if (auto s = polar::pfadn::save_model_file(*m, model_path); !s.ok()) {
      std::fprintf(stderr, "polar-batch-bench: %s\n", s.message().c_str());
      return 1;
    }
    origin = h5.string() + " (Keras import)";
  }
  polar::DemosaicSettings settings;
  settings.method = "pfadn";
  settings.model = model_path;
  settings.threads = o.threads;
  const auto precision = polar::kernels::parse_precision(o.precision);
  if (!precision)
    usage(("--precision '" + o.precision + "' is not one of " + std::string(polar::kernels::precision_names())).c_str());
  settings.precision = *precision;
  auto out_planes = polarctl::parse_batch_planes(o.planes);
  if (!out_planes.ok())
    usage(out_planes.message().c_str());
  auto compression = polar::recording::Compression::parse(o.compression);
  if (!compression.ok())
    usage(compression.message().c_str());

  // REC.h5: `frames` frames cycling over `distinct` synthetic mosaics, 12-bit, sensor phase.
  std::vector<std::vector<std::uint16_t>> codes;
  std::vector<polar::ImageF> mosaics;
  for (int k = 0; k < o.distinct; ++k) {
    codes.push_back(synthetic_codes(o.width, o.height, 2448u + unsigned(k)));
    polar::ImageF m(o.width, o.height);
    for (std::size_t i = 0; i < codes.back().size(); ++i)
      m.data()[i] = float(codes.back()[i]) * (1.0f / 4095.0f);
    mosaics.push_back(std::move(m));
  }
  const std::string rec = (dir / "rec.h5").string(), out = (dir / "out.h5").string();
  {
    fs::remove(rec);
    polar::recording::RecordingInfo info;
    info.source = "polar-batch-bench";
    info.pixel_format = "Mono12p";
    info.pixel_bits = 12;
    info.width = o.width;
    info.height = o.height;
    info.compression = *compression;
    auto writer = polar::recording::RecordingWriter::create(rec, info);
    if (!writer.ok()) {
      std::fprintf(stderr, "polar-batch-bench: %s\n", writer.message().c_str());
      return 1;
    }
    for (int i = 0; i < o.frames; ++i) {
      polar::recording::FrameRecord r;
      r.frame_id = r.sequence = std::uint64_t(i + 1);
      if (auto s = (*writer)->append(r, codes[std::size_t(i) % codes.size()]); !s.ok()) {
        std::fprintf(stderr, "polar-batch-bench: %s\n", s.message().c_str());
        return 1;
      }
    }
    if (auto s = (*writer)->close(true); !s.ok()) {
      std::fprintf(stderr, "polar-batch-bench: %s\n", s.message().c_str());
      return 1;
    }
  }

  auto demosaicer = polar::make_demosaicer(settings, polar::kernels::select_kernel_set());
  if (!demosaicer.ok()) {
    std::fprintf(stderr, "polar-batch-bench: %s\n", demosaicer.message().c_str());
    return 1;
  }
  const auto &desc = (*demosaicer)->description();
  std::printf("PFADN batch reprocessing vs in memory: %d frames of %dx%d (12-bit, %d distinct), model %s\n", o.frames,
              o.width, o.height, o.distinct, origin.c_str());
  std::printf("tier %s, precision %s, %d threads, %d frames in flight, compression %s, output planes %s, files in %s\n",
              desc.kernel_tier.c_str(), o.precision.c_str(), desc.threads, o.slots, compression->name().c_str(),
              o.planes.c_str(), dir.c_str());
  std::printf("times: wall clock; the machine may be shared (load average: see uptime)\n\n");

  // Warm-up: page in the weights and scratch of every worker.
  std::vector<polar::PolarPlanes> planes;
  (void)in_memory_seconds(**demosaicer, mosaics, std::max(o.slots, 2 * desc.threads), o.slots, planes);

  double cpu0 = cpu_seconds();
  const double mem1 = in_memory_seconds(**demosaicer, mosaics, o.frames, o.slots, planes);
  const double mem1_cpu = cpu_seconds() - cpu0;

  auto source = polarctl::open_batch_source(rec, {});
  if (!source.ok()) {
    std::fprintf(stderr, "polar-batch-bench: %s\n", source.message().c_str());
    return 1;
  }
  polarctl::BatchSinkOptions so;
  so.overwrite = true;
  so.compression = *compression;
  so.planes = *out_planes;
  so.settings_text = polarctl::batch_settings_text(rec, "pfadn", model_path, o.precision, settings.tile, "", so.planes);
  auto sink = polarctl::open_batch_sink(out, **source, so);
  if (!sink.ok()) {
    std::fprintf(stderr, "polar-batch-bench: %s\n", sink.message().c_str());
    return 1;
  }
  polarctl::BatchRunOptions ro;
  ro.slots = o.slots;
  cpu0 = cpu_seconds();
  auto batch = polarctl::run_batch(**source, **sink, **demosaicer, ro);
  const double batch_cpu = cpu_seconds() - cpu0;
  if (!batch.ok() || batch->written != std::uint64_t(o.frames)) {
    std::fprintf(stderr, "polar-batch-bench: batch: %s\n", batch.ok() ? "not every frame written" : batch.message().c_str());
    return 1;
  }

  cpu0 = cpu_seconds();
  const double mem2 = in_memory_seconds(**demosaicer, mosaics, o.frames, o.slots, planes);
  const double mem2_cpu = cpu_seconds() - cpu0;

  // What writing alone costs: the batch's output frames (codes and three planes) appended
  // to a recording with nothing computing beside it, for a part of the frames.
  const int write_frames = std::min(o.frames, 20);
  double write_wall = 0, write_cpu = 0;
  {
    const std::string only = (dir / "write-only.h5").string();
    fs::remove(only);
    polar::recording::RecordingInfo info = (*source)->info();
    info.planes = *out_planes;
    info.compression = *compression;
    auto writer = polar::recording::RecordingWriter::create(only, info);
    if (!writer.ok()) {
      std::fprintf(stderr, "polar-batch-bench: %s\n", writer.message().c_str());
      return 1;
    }
    const polar::PolarPlanes &p = planes.front();
    std::vector<std::span<const float>> spans;
    for (const auto &name : *out_planes)
      spans.push_back(polarctl::batch_plane(p, name).span());
    cpu0 = cpu_seconds();
    const auto start = Clock::now();
    for (int i = 0; i < write_frames; ++i) {
      polar::recording::FrameRecord r;
      r.frame_id = r.sequence = std::uint64_t(i + 1);
      if (auto s = (*writer)->append(r, codes[std::size_t(i) % codes.size()], spans); !s.ok()) {
        std::fprintf(stderr, "polar-batch-bench: %s\n", s.message().c_str());
        return 1;
      }
    }
    (void)(*writer)->close(true);
    write_wall = std::chrono::duration<double>(Clock::now() - start).count();
    write_cpu = cpu_seconds() - cpu0;
    fs::remove(only);
  }

  const double n = o.frames;
  const double mem_ms = 1000.0 * (mem1 + mem2) / (2 * n), batch_ms = 1000.0 * batch->seconds / n;
  std::error_code ec;
  const double out_mb = double(fs::file_size(out, ec)) / 1e6, in_mb = double(fs::file_size(rec, ec)) / 1e6;
  std::printf("%-28s %10s %10s %12s\n", "", "ms/frame", "fps", "CPU s/frame");
  std::printf("%-28s %10.1f %10.2f %12.3f\n", "in memory (before)", 1000.0 * mem1 / n, n / mem1, mem1_cpu / n);
  std::printf("%-28s %10.1f %10.2f %12.3f\n", "batch REC.h5 -> OUT.h5", batch_ms, n / batch->seconds, batch_cpu / n);
  std::printf("%-28s %10.1f %10.2f %12.3f\n", "in memory (after)", 1000.0 * mem2 / n, n / mem2, mem2_cpu / n);
  std::printf("%-28s %10.1f %10.2f %12.3f   (%d frames, nothing computing)\n", "writing OUT.h5 only",
              1000.0 * write_wall / write_frames, write_frames / write_wall, write_cpu / write_frames, write_frames);
  const double mem_cpu = (mem1_cpu + mem2_cpu) / (2 * n);
  std::printf("\nbatch / in memory (mean of before and after): %.3f  (goal: <= 1.10)\n", batch_ms / mem_ms);
  std::printf("CPU per frame: batch / in memory %.3f; writing alone takes %.3f s = %.0f%% of the computing's %.3f s, "
              "which the batch needs on top when every core computes\n",
              batch_cpu / n / mem_cpu, write_cpu / write_frames, 100.0 * write_cpu / write_frames / mem_cpu, mem_cpu);
  std::printf("files: REC.h5 %.0f MB read, OUT.h5 %.0f MB written (%.0f MB/s)\n", in_mb, out_mb,
              out_mb / batch->seconds);
  std::printf("beside the computing, per frame: reading + normalising %.1f ms, writing %.1f ms (wall, on their own "
              "threads)\n",
              1000.0 * batch->read_seconds / n, 1000.0 * batch->write_seconds / n);
  fs::remove(out, ec);
  fs::remove(rec, ec);
  if (own_dir)
    fs::remove_all(dir, ec);
  return 0;
}
