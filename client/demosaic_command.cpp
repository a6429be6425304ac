// polarctl demosaic: the offline path (README, "Using it offline") — a raw mosaic file in,
// float TIFF planes and PNG previews out, with any method, model and mosaic phase; with
// --output, batch reprocessing of a recording or a directory of mosaics (client/batch_command.h).
// Hostile input is bounded: the input's (and the truth files') declared size is checked
// against --max-pixels from the header before decoding (core/image_header.h); the outputs
// are staged under temporary names and renamed into place only when all were written
// (core/staged_files.h); an option the chosen method does not use is a usage error.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>

#include "batch_command.h"
#include "batch_sink.h"
#include "batch_source.h"
#include "commands.h"
#include "core/mosaic_io.h"
#include "core/quality_metrics.h"
#include "core/staged_files.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaic_factory.h"
#include "demosaic_confidence.h"
#include "kernels/kernel_set.h"
#include "option_parser.h"
#include "views/preview_images.h"

namespace polarctl {
namespace {

int fail(const std::string &message) {
  std::cerr << "polarctl demosaic: " << message << "\n";
  return 1;
}

// Scores the result against ground truth written by polar-synth (truth_s0/aolp/dolp.tiff).
// With the confidence planes: the fraction of valid pixels whose true AoLP lies within
// +-1 aolp_sigma (docs/confidence.md).
int print_sigma_coverage(const polar::PolarPlanes &planes, const polar::ImageF &truth_aolp, int border) {
  if (planes.validity.empty() || planes.aolp_sigma.empty())
    return 0;
  auto c = polar::measure_sigma_coverage(planes.aolp, planes.aolp_sigma, planes.validity, truth_aolp, border);
  if (!c.ok())
    return fail("--truth-dir: " + c.message());
  std::cout << std::fixed << std::setprecision(1) << "confidence: " << c->valid << " valid pixels ("
            << 100.0 * c->valid_fraction() << "%), true AoLP within +-1 aolp_sigma at " << 100.0 * c->within_fraction()
            << "% of them (68.3% when calibrated)\n";
  return 0;
}

int compare_with_truth(const std::string &dir, const polar::PolarPlanes &planes, const std::string &method,
                       const polar::ImageLimits &limits) {
  auto s0 = polar::read_float_tiff(dir + "/truth_s0.tiff", limits);
  auto aolp = polar::read_float_tiff(dir + "/truth_aolp.tiff", limits);
  auto dolp = polar::read_float_tiff(dir + "/truth_dolp.tiff", limits);
  for (const auto *r : {&s0, &aolp, &dolp})
    if (!r->ok())
      return fail("--truth-dir: " + r->message());
  polar::QualityOptions options;
  options.border = 8;
  auto q = polar::measure_quality(planes.s0, planes.aolp, planes.dolp, *s0, *aolp, *dolp, options);
  if (!q.ok())
    return fail("--truth-dir: " + q.message());
  std::cout << std::fixed << std::setprecision(3) << "accuracy " << method << ": S0 PSNR " << q->s0_psnr_db
            << " dB, S0 MAE " << q->s0_mae << ", AoLP MAE " << q->aolp_mae_deg_masked << " deg (DoLP >= "
            << options.dolp_mask_threshold << "), " << q->aolp_mae_deg << " deg (all), DoLP MAE " << q->dolp_mae
            << "\n";
  return print_sigma_coverage(planes, *aolp, options.border);
}

// Options that only some methods use (the rest apply to every method).
struct MethodOption {
  const char *name;
  const char *methods; // for the message
  bool (*uses)(const std::string &method);
};
const MethodOption kMethodOptions[] = {
    {"model", "pfadn", [](const std::string &m) { return m == "pfadn"; }},
    // A classical method runs one frame on one worker (demosaic/per_worker_demosaicer.h).
    {"threads", "pfadn", [](const std::string &m) { return m == "pfadn"; }},
    // The classical methods compute in fp32 (kernels/precision.h is the PFADN layers').
    {"precision", "pfadn", [](const std::string &m) { return m == "pfadn"; }},
};

// Options of one mode only: the single file (--output-dir) or the batch (--output).
const std::vector<std::string> kSingleOnly = {"output-dir", "truth-dir", "all-planes", "no-previews"};
const std::vector<std::string> kBatchOnly = {"overwrite", "max-frames", "progress-every", "compression", "planes"};

} // namespace

int demosaic_command(Args args) {
  OptionParser p("polarctl demosaic --input RAW.png|.tiff --output-dir DIR [--method M] [options]\n"
                 "       polarctl demosaic --input REC.h5|DIR --output OUT.h5|DIR [--method M] [options]",
                 "Demosaics one raw IMX250MZR mosaic offline. Writes intensity.tiff (S0 in [0,2] of full\n"
                 "scale), aolp.tiff (radians, [-pi/2, pi/2)), dolp.tiff ([0,1]) as 32-bit float TIFF,\n"
                 "and previews intensity.png, aolp.png, dolp.png, composite.png. Outputs are written\n"
                 "under temporary names and renamed into place once all are complete, so a failed run\n"
                 "leaves none. An option the chosen method does not use is a usage error.\n"
                 "\n"
                 "With --output: batch reprocessing. Every frame of a recording (REC.h5) or of a\n"
                 "directory of mosaics (polarctl record's frameNNNNNN/ layout, or *.png/*.tif files in\n"
                 "name order) is demosaiced on the pool at full speed (reading, computing and writing\n"
                 "overlap) into OUT.h5 (the input's /mosaic and /frames, planes s0, aolp, dolp under\n"
                 "/planes, the settings in the config attribute) or OUT/<frame>/{intensity,aolp,dolp}.tiff;\n"
                 "--confidence adds validity (uint8 in OUT.h5, validity.png) and aolp_sigma.\n"
                 "A rerun with the same arguments continues after the last complete frame; Ctrl-C stops\n"
                 "after the frames in flight. Progress: a bar on a terminal, else a line per N frames.");
  p.add_value("input", "FILE|DIR",
              "raw mosaic: 8/16-bit grayscale PNG or TIFF, or 32-bit float TIFF; with --output also a\n"
              "recording (*.h5, *.hdf5) or a directory of mosaics");
  p.add_value("output-dir", "DIR", "where the planes and previews of one mosaic go (created if missing)");
  p.add_value("output", "OUT.h5|DIR", "batch mode: the output recording (*.h5, *.hdf5) or directory");
  p.add_flag("overwrite", "batch mode: start the output over instead of continuing it");
  p.add_value("max-frames", "N", "batch mode: at most N frames in this run (a rerun continues)");
  p.add_value("progress-every", "N", "batch mode: a progress line every N frames when not on a terminal", "10");
  p.add_value("planes", "LIST",
              "batch mode: the planes each frame's output holds, of " + std::string(kBatchPlaneNames) +
                  "\n(s0 is intensity.tiff, validity validity.png in a directory; validity and aolp_sigma are\n"
                  "the confidence planes of --confidence)",
              "s0,aolp,dolp");
  p.add_value("compression", "C",
              "batch mode, OUT.h5: none, deflate[:N], shuffle-deflate[:N] (default: the input recording's)");
  p.add_value("method", "M", "demosaic method: " + polar::demosaic_method_list(), "bilinear");
  p.add_value("model", "FILE", "PFADN model file (method pfadn only; default: the model shipped with polard)");
  p.add_value("phase", "P",
              "mosaic phase of the file: top-left 2x2 cell such as 90-45/135-0 (the sensor's own), or dx,dy",
              "90-45/135-0");
  p.add_value("bits", "N", "significant bits of a 16-bit file, e.g. 12 (default: the file's depth)");
  p.add_value("threads", "N", "worker threads (method pfadn only; default: all cores)");
  p.add_value("precision", "P",
              "arithmetic of the PFADN layers: " + std::string(polar::kernels::precision_names()) +
                  " (method pfadn only; bf16 needs a CPU with AVX512_BF16; docs/accuracy.md gives its loss)",
              "fp32");
  p.add_value("max-pixels", "N",
              "refuse an input or truth file whose header declares more than N pixels, before decoding it",
              std::to_string(polar::kDefaultMaxImagePixels));
  p.add_value("truth-dir", "DIR", "also print accuracy against truth_s0/aolp/dolp.tiff in DIR (polar-synth output)");
  p.add_flag("all-planes", "also write s0.tiff, s1.tiff and s2.tiff");
  p.add_flag("confidence",
             "also write validity.png (per pixel: 0 valid, else bits 1 saturated, 2 dark, 4 unpolarised)\n"
             "and aolp_sigma.tiff (the AoLP standard deviation, radians), with the IMX250MZR noise model\n"
             "at --gain-db (docs/confidence.md); with --truth-dir also the sigma's coverage; in batch mode\n"
             "adds validity,aolp_sigma to --planes");
  p.add_value("gain-db", "DB",
              "with --confidence: the analog gain the mosaic was captured at (batch mode: default each\n"
              "frame's recorded gain, 0 for plain image files)",
              "0");
  p.add_value("full-well", "E", "with --confidence: electrons at full scale at 0 dB", "10500");
  p.add_value("read-noise", "E", "with --confidence: read noise in electrons", "2.5");
  p.add_flag("no-previews", "skip the PNG previews");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (!p.positional().empty()) {
    std::cerr << "polarctl demosaic: unexpected argument '" << p.positional().front() << "'\n";
    return 2;
  }
  const bool batch = p.has("output");
  if (!p.has("input") || (!batch && !p.has("output-dir"))) {
    std::cerr << "polarctl demosaic: "
              << (p.has("input") ? "--output-dir is required (or --output for batch mode)" : "--input is required")
              << "\n(run with --help for all options)\n";
    return 2;
  }
  for (const std::string &name : batch ? kSingleOnly : kBatchOnly)
    if (p.has(name))
      return p.usage_error("--" + name + (batch ? " is for one image file (--output-dir); batch mode "
                                                               "(--output) does not use it"
                                                             : " is used only in batch mode (--output)"));
  std::error_code ec;
  const std::string input = *p.value("input");
  if (!batch && (is_recording_path(input) || std::filesystem::is_directory(input, ec)))
    return p.usage_error("--input '" + input + "' is a recording or a directory: batch mode writes --output OUT.h5|DIR");
  if (batch && is_recording_path(input))
    for (const char *name : {"bits", "phase"})
      if (p.has(name))
        return p.usage_error("--" + std::string(name) + ": a recording carries its own (pixel_bits, each frame's phase)");

  std::string error;
  polar::DemosaicSettings settings;
  settings.method = *p.value("method");
  const auto methods = polar::demosaic_methods();
  if (std::find(methods.begin(), methods.end(), settings.method) != methods.end())
    for (const auto &o : kMethodOptions)
      if (p.has(o.name) && !o.uses(settings.method))
        return p.usage_error("--" + std::string(o.name) + " is used only by --method " + o.methods +
                             "; --method " + settings.method + " ignores it (drop the option)");
  if (auto model = p.value("model"))
    settings.model = *model;
  if (auto threads = p.integer("threads", 1, 256, error))
    settings.threads = int(*threads);
  if (auto precision = p.value("precision")) {
    const auto parsed = polar::kernels::parse_precision(*precision);
    if (!parsed)
      return p.usage_error("--precision '" + *precision + "' is not " +
                           (*precision == "int8" ? "available in this build (no int8 PFADN kernels yet); use one of "
                                                 : "one of ") +
                           std::string(polar::kernels::precision_names()));
    settings.precision = *parsed;
  }
  polar::MosaicFileOptions file_options;
  if (auto bits = p.integer("bits", 1, 16, error))
    file_options.bits = int(*bits);
  if (auto max_pixels = p.integer("max-pixels", 1, 1L << 40, error))
    file_options.limits.max_pixels = std::uint64_t(*max_pixels);
  file_options.limits.raise_hint = "--max-pixels N raises it";
  if (!error.empty()) {
    std::cerr << "polarctl demosaic: " << error << "\n";
    return 2;
  }
  auto phase = polar::MosaicPhase::parse(*p.value("phase"));
  if (!phase.ok()) {
    std::cerr << "polarctl demosaic: --phase: " << phase.message() << "\n";
    return 2;
  }

  // The noise-model options are for the confidence planes only (--confidence, or in batch mode
  // validity/aolp_sigma in --planes).
  std::string planes_text = p.value("planes").value_or("");
  bool wants_confidence = p.has("confidence");
  if (batch) {
    auto planes = parse_batch_planes(planes_text);
    if (!planes.ok())
      return p.usage_error(planes.message());
    // --confidence: both confidence planes, after those --planes lists.
    if (wants_confidence)
      for (const char *name : {"validity", "aolp_sigma"})
        if (std::find(planes->begin(), planes->end(), name) == planes->end())
          planes_text += std::string(",") + name;
    wants_confidence = wants_confidence || std::any_of(planes->begin(), planes->end(), is_confidence_plane);
  }
  for (const char *name : kConfidenceOptionNames)
    if (p.has(name) && !wants_confidence)
      return p.usage_error("--" + std::string(name) + " is used only with --confidence" +
                           (batch ? " or validity/aolp_sigma in --planes" : ""));
  std::optional<DemosaicConfidence> confidence;
  if (wants_confidence) {
    confidence = parse_demosaic_confidence(p, settings.method, error);
    if (!confidence)
      return p.usage_error(error);
  }

  if (batch) {
    BatchCommand command;
    command.input = input;
    command.output = *p.value("output");
    command.settings = settings;
    command.bits = file_options.bits;
    command.phase = *phase;
    command.limits = file_options.limits;
    command.compression = p.value("compression").value_or("");
    command.planes = planes_text;
    command.confidence = confidence;
    command.overwrite = p.has("overwrite");
    if (auto n = p.integer("max-frames", 1, 1L << 40, error))
      command.max_frames = std::uint64_t(*n);
    if (auto n = p.integer("progress-every", 1, 1L << 30, error))
      command.progress_every = std::uint64_t(*n);
    if (!error.empty()) {
      std::cerr << "polarctl demosaic: " << error << "\n";
      return 2;
    }
    return run_batch_command(command);
  }

  auto mosaic = polar::read_mosaic_file(input, file_options);
  if (!mosaic.ok())
    return fail(mosaic.message());
  auto demosaicer = polar::make_demosaicer(settings, polar::kernels::select_kernel_set());
  if (!demosaicer.ok())
    return fail(demosaicer.message());

  polar::PolarPlanes planes;
  const auto start = std::chrono::steady_clock::now();
  if (auto s = (*demosaicer)->run(*mosaic, *phase, planes); !s.ok())
    return fail(s.message());
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  if (confidence) {
    // A bare image file records no gain: 0 dB unless --gain-db says otherwise.
    if (auto s = add_demosaic_confidence(*confidence, *mosaic, file_options.bits ? file_options.bits : 12, 0.0, planes);
        !s.ok())
      return fail(s.message());
  }

  const std::string dir = *p.value("output-dir");
  std::filesystem::create_directories(dir, ec);
  if (ec)
    return fail("cannot create output directory '" + dir + "': " + ec.message());
  std::vector<std::pair<std::string, const polar::ImageF *>> outputs = {
      {"intensity.tiff", &planes.s0}, {"aolp.tiff", &planes.aolp}, {"dolp.tiff", &planes.dolp}};
  if (p.has("all-planes"))
    outputs.insert(outputs.end(), {{"s0.tiff", &planes.s0}, {"s1.tiff", &planes.s1}, {"s2.tiff", &planes.s2}});
  // Every output is staged first; none gets its name unless all were written (a failure
  // returns here and `staged` removes its temporary files).
  polar::StagedFiles staged(dir);
  for (const auto &[name, plane] : outputs) {
    auto bytes = polar::encode_float_tiff(*plane);
    if (!bytes.ok())
      return fail("could not write '" + dir + "/" + name + "': " + bytes.message());
    if (auto s = staged.add(name, *bytes); !s.ok())
      return fail(s.message());
  }
  if (confidence) {
    auto sigma = polar::encode_float_tiff(planes.aolp_sigma);
    auto validity = polar::encode_u8_png(planes.validity);
    if (!sigma.ok() || !validity.ok())
      return fail("could not write the confidence planes: " + (sigma.ok() ? validity.message() : sigma.message()));
    if (auto s = staged.add("aolp_sigma.tiff", *sigma); !s.ok())
      return fail(s.message());
    if (auto s = staged.add("validity.png", *validity); !s.ok())
      return fail(s.message());
  }
  if (!p.has("no-previews")) {
    auto previews = polar::views::encode_previews(planes);
    if (!previews.ok())
      return fail(previews.message());
    for (const auto &[name, bytes] : *previews)
      if (auto s = staged.add(name, bytes); !s.ok())
        return fail(s.message());
  }
  if (auto s = staged.commit(); !s.ok())
    return fail(s.message());

  std::cout << "demosaiced " << mosaic->width() << "x" << mosaic->height() << " with "
            << (*demosaicer)->description().method
            << (settings.method == "pfadn" ? " (" + std::string(polar::kernels::precision_name(settings.precision)) + ")"
                                           : std::string())
            << " in " << std::fixed << std::setprecision(1) << ms << " ms -> " << dir
            << "\n";
  if (auto truth = p.value("truth-dir"))
    return compare_with_truth(*truth, planes, (*demosaicer)->description().method, file_options.limits);
  return 0;
}

} // namespace polarctl
