// polarctl model: PFADN model files.
//   polarctl model import-keras IN.h5 -o OUT.pfadn [options]   Keras HDF5 -> model file
//   polarctl model info FILE                                     what a model file holds
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <vector>

#include "commands.h"
#include "model_import/keras_import.h"
#include "demosaic/pfadn/model_file.h"
#include "demosaic/pfadn/network.h"
#include "option_parser.h"

namespace polarctl {
namespace {

using polar::pfadn::Model;

constexpr const char *kUsage = "usage: polarctl model import-keras IN.h5 -o OUT.pfadn [options]\n"
                               "       polarctl model info FILE\n"
                               "(polarctl model SUBCOMMAND --help for each)\n";

std::string shape_text(const std::vector<int> &shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i)
    s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

void describe(const Model &m, std::ostream &out, bool with_tensors) {
  auto field = [&](const char *name, const std::string &value) {
    out << "  " << std::left << std::setw(22) << name << (value.empty() ? "-" : value) << "\n";
  };
  field("name", m.name);
  field("architecture", m.architecture + " version " + std::to_string(m.architecture_version));
  std::ostringstream scale;
  scale << m.input_scale << " x normalised pixel";
  field("input scaling", scale.str());
  field("mosaic layout", m.mosaic_layout.name() + " (top-left 2x2 cell)");
  field("AoLP", std::string(m.aolp_sign < 0 ? "-" : "+") + "0.5*atan2(v, u)");
  field("intensity output", m.intensity_meaning == polar::pfadn::IntensityMeaning::HalfS0
                                ? "half_s0 (raw output is S0/2; the engine doubles it)"
                                : "s0 (raw output is S0)");
  field("source", m.provenance.source);
  field("training data", m.provenance.training_data);
  field("date", m.provenance.date);
  field("camera serial", m.provenance.camera_serial);
  field("written by", m.provenance.tool);
  field("notes", m.provenance.notes);
  std::ostringstream params;
  params << m.parameter_count() << " in " << m.tensors.size() << " tensors; "
         << polar::pfadn::macs_per_pixel() << " MAC per output pixel";
  field("parameters", params.str());
  if (!with_tensors)
    return;
  out << "  tensors:\n";
  for (const auto &spec : polar::pfadn::expected_tensors())
    if (const auto *t = m.find(spec.name))
      out << "    " << std::left << std::setw(24) << t->name << shape_text(t->shape) << "\n";
}

int import_keras(Args args) {
  // -o is the short form of --output.
  std::vector<std::string_view> expanded;
  for (std::string_view a : args)
    expanded.push_back(a == "-o" ? std::string_view("--output") : a);
  OptionParser p("polarctl model import-keras IN.h5 -o OUT.pfadn [options]",
                 "Imports the PFADN authors' Keras HDF5 weights into a polard model file. Layers are\n"
                 "mapped by name and creation order and every shape is checked. What the intensity output\n"
                 "means and the AoLP sign are measured on synthetic flat fields unless given.");
  p.add_value("output", "FILE", "model file to write (also -o)");
  p.add_value("name", "N", "model name (default: the input file name without .h5)");
  p.add_value("intensity-scale", "s0|half_s0|auto", "what the raw intensity output means", "auto");
  p.add_value("aolp-sign", "-1|+1|auto", "AoLP = sign * 0.5 * atan2(v, u); the authors' weights need -1", "auto");
  p.add_value("input-scale", "S", "the network sees S x the normalised pixel (authors: uint8/255, so 1)", "1");
  p.add_value("mosaic-layout", "P", "mosaic phase the network was trained on (top-left cell, or dx,dy)",
              "90-45/135-0");
  p.add_value("source", "TEXT", "provenance: where the weights come from (default: the file and Keras version)");
  p.add_value("training-data", "TEXT", "provenance: what the network was trained on");
  p.add_value("date", "YYYY-MM-DD", "provenance: date of training or import (default: today)");
  p.add_value("camera-serial", "S", "provenance: the camera a fine-tuned model is for");
  p.add_value("notes", "TEXT", "provenance: free text");
  if (auto o = p.parse(expanded); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (p.positional().size() != 1) {
    std::cerr << "polarctl model import-keras: expected exactly one input .h5 file, got " << p.positional().size()
              << "\n" << kUsage;
    return 2;
  }
  if (!p.has("output")) {
    std::cerr << "polarctl model import-keras: -o/--output FILE is required\n" << kUsage;
    return 2;
  }

  polar::pfadn::KerasImportOptions options;
  options.name = p.value("name").value_or("");
  if (const std::string v = *p.value("intensity-scale"); v != "auto") {
    auto m = polar::pfadn::parse_intensity_meaning(v);
    if (!m) {
      std::cerr << "polarctl model import-keras: --intensity-scale: " << m.message() << " or auto\n";
      return 2;
    }
    options.intensity_meaning = *m;
  }
  if (const std::string v = *p.value("aolp-sign"); v != "auto") {
    if (v != "-1" && v != "+1" && v != "1") {
      std::cerr << "polarctl model import-keras: --aolp-sign '" << v << "' is not one of -1, +1, auto\n";
      return 2;
    }
    options.aolp_sign = v == "-1" ? -1 : 1;
  }
  std::string error;
  const auto scale = p.real("input-scale", 1e-6, 1e6, error);
  if (!scale) {
    std::cerr << "polarctl model import-keras: " << error << "\n";
    return 2;
  }
  options.input_scale = float(*scale);
  auto layout = polar::MosaicPhase::parse(*p.value("mosaic-layout"));
  if (!layout) {
    std::cerr << "polarctl model import-keras: --mosaic-layout: " << layout.message() << "\n";
    return 2;
  }
  options.mosaic_layout = *layout;
  options.provenance.source = p.value("source").value_or("");
  options.provenance.training_data = p.value("training-data").value_or("");
  options.provenance.date = p.value("date").value_or("");
  options.provenance.camera_serial = p.value("camera-serial").value_or("");
  options.provenance.notes = p.value("notes").value_or("");

  const std::string input = p.positional().front();
  const std::string output = *p.value("output");
  polar::pfadn::KerasImportReport report;
  auto model = polar::pfadn::import_keras_h5(input, options, &report);
  if (!model) {
    std::cerr << "polarctl model import-keras: " << model.message() << "\n";
    return 1;
  }
  std::cout << "layers of " << input << ":\n";
  for (const auto &line : report.mapping)
    std::cout << "  " << line << "\n";
  for (const auto &line : report.notes)
    std::cout << line << "\n";
  if (auto s = polar::pfadn::save_model_file(*model, output); !s) {
    std::cerr << "polarctl model import-keras: " << s.message() << "\n";
    return 1;
  }
  std::cout << "wrote " << output << ":\n";
  describe(*model, std::cout, false);
  return 0;
}

int info(Args args) {
  OptionParser p("polarctl model info FILE", "Prints what a polard model file holds (after validating it).");
  if (auto o = p.parse(args); o != OptionParser::Outcome::Ok)
    return p.finish(o);
  if (p.positional().size() != 1) {
    std::cerr << "polarctl model info: expected exactly one model file\n" << kUsage;
    return 2;
  }
  const std::string path = p.positional().front();
  auto model = polar::pfadn::load_model_file(path);
  if (!model) {
    std::cerr << "polarctl model info: " << model.message() << "\n";
    return 1;
  }
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  std::cout << path << " (" << bytes << " bytes, format version " << polar::pfadn::kModelFileFormatVersion << "):\n";
  describe(*model, std::cout, true);
  return 0;
}

} // namespace

int model_command(Args args) {
  if (args.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string_view sub = args.front();
  if (sub == "--help" || sub == "-h" || sub == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (sub == "import-keras")
    return import_keras(args.subspan(1));
  if (sub == "info")
    return info(args.subspan(1));
  std::cerr << "polarctl model: unknown subcommand '" << sub << "' (expected import-keras or info)\n" << kUsage;
  return 2;
}

} // namespace polarctl
