// polarctl demosaic's batch mode (client/batch_command.h): source, demosaicer, sink, loop.
#include "batch_command.h"

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <unistd.h>

#include "batch_progress.h"
#include "batch_runner.h"
#include "batch_sink.h"
#include "batch_source.h"
#include "demosaic/demosaic_factory.h"
#include "kernels/kernel_set.h"
#include "stop_signal.h"

namespace polarctl {
namespace {

int fail(const std::string &message) {
  std::cerr << "polarctl demosaic: " << message << "\n";
  return 1;
}

// Absolute, so that a rerun from another directory resumes (the settings text is compared).
std::string absolute(const std::string &path) {
  std::error_code ec;
  const auto p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
  return ec ? path : p.string();
}

} // namespace

int run_batch_command(const BatchCommand &command) {
  // The output must not be the input (nor the input's directory): --overwrite would delete it.
  std::error_code ec;
  if (absolute(command.input) == absolute(command.output) ||
      std::filesystem::equivalent(command.input, command.output, ec))
    return fail("--output '" + command.output + "' is the input itself; write the results somewhere else");
  BatchSourceOptions source_options;
  source_options.bits = command.bits;
  source_options.phase = command.phase;
  source_options.limits = command.limits;
  auto source = open_batch_source(command.input, source_options);
  if (!source.ok())
    return fail(source.message());
  const auto &info = (*source)->info();

  auto demosaicer = polar::make_demosaicer(command.settings, polar::kernels::select_kernel_set());
  if (!demosaicer.ok())
    return fail(demosaicer.message());
  const bool pfadn = command.settings.method == "pfadn";
  const std::string precision(polar::kernels::precision_name(command.settings.precision));

  BatchSinkOptions sink_options;
  auto planes = parse_batch_planes(command.planes);
  if (!planes.ok())
    return fail(planes.message());
  sink_options.planes = *planes;
  sink_options.overwrite = command.overwrite;
  const auto wants = [&](const char *name) {
    return std::find(planes->begin(), planes->end(), name) != planes->end();
  };
  const bool want_validity = wants("validity"), want_sigma = wants("aolp_sigma");
  DemosaicConfidence confidence;
  if (command.confidence)
    confidence = *command.confidence;
  else
    confidence.calibration = polar::confidence_calibration(command.settings.method);
  sink_options.settings_text = batch_settings_text(
      absolute(command.input), command.settings.method,
      pfadn ? absolute(command.settings.model.empty() ? polar::default_model_path() : command.settings.model) : "",
      precision, command.settings.tile, info.config, sink_options.planes,
      want_validity || want_sigma ? demosaic_confidence_text(confidence) : std::string());
  sink_options.compression = info.compression;
  if (!command.compression.empty()) {
    auto c = polar::recording::Compression::parse(command.compression);
    if (!c.ok())
      return fail("--compression: " + c.message());
    sink_options.compression = *c;
  }
  auto sink = open_batch_sink(command.output, **source, sink_options);
  if (!sink.ok())
    return fail(sink.message());
  if ((*sink)->complete()) {
    std::cout << command.output << " is already complete (" << (*sink)->frames_done()
              << " frames); nothing to do (--overwrite starts it over)\n";
    return 0;
  }
  if ((*sink)->frames_done() > 0)
    std::cerr << "resuming " << command.output << " after frame " << (*sink)->frames_done() << " of "
              << (*source)->frames() << "\n";

  StopSignal stop;
  ProgressReporter reporter(std::cerr, ::isatty(STDERR_FILENO) == 1, command.progress_every);
  BatchRunOptions options;
  options.max_frames = command.max_frames;
  options.stop_requested = [&stop] { return stop.requested(); };
  options.progress = [&reporter](const BatchProgress &p) { reporter.update(p); };
  if (want_validity || want_sigma)
    // At the sensor's depth, as polard computes them for the camera's frames.
    options.after_demosaic = [&, bits = info.pixel_bits](const BatchFrame &frame, const polar::ImageF &mosaic,
                                                          polar::PolarPlanes &out) {
      return add_demosaic_confidence(confidence, mosaic, bits, frame.record.gain_db, out, want_validity, want_sigma);
    };
  auto result = run_batch(**source, **sink, **demosaicer, options);
  reporter.finish();
  if (!result.ok())
    return fail(result.message() + " (the frames before it are in " + command.output +
                "; rerun the same command to continue)");

  const std::uint64_t done = (*sink)->frames_done() + result->written;
  std::cout << "demosaiced " << result->written << " frames of " << info.width << "x" << info.height << " with "
            << (*demosaicer)->description().method << (pfadn ? " (" + precision + ")" : std::string()) << " in "
            << std::fixed << std::setprecision(1) << result->seconds << " s";
  if (result->written)
    std::cout << ": " << std::setprecision(1) << 1000.0 * result->seconds / double(result->written) << " ms/frame, "
              << std::setprecision(2) << double(result->written) / result->seconds << " fps (reading "
              << std::setprecision(1) << 1000.0 * result->read_seconds / double(result->written) << ", writing "
              << 1000.0 * result->write_seconds / double(result->written) << " ms/frame beside it)";
  std::cout << " -> " << command.output << " (" << done << "/" << (*source)->frames() << " frames"
            << (result->finished ? ", complete" : "") << ")\n";
  if (!result->finished)
    std::cout << (result->stopped ? "stopped" : "--max-frames reached")
              << ": rerun the same command to continue after frame " << done << "\n";
  return 0;
}

} // namespace polarctl
