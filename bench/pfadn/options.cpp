#include "options.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace pfadn_bench {
namespace {

[[noreturn]] void usage(const char *problem) {
  std::fprintf(stderr,
               "polar-pfadn-bench: %s\n"
               "usage: polar-pfadn-bench [--model FILE] [--runs N] [--width W --height H] [--tile T|WxH]\n"
               "                         [--threads 1,2] [--tiers avx512,avx2,generic] [--reference]\n"
               "                         [--baseline-runs N] [--torch-runs N] [--no-opencv] [--no-torch]\n"
               "                         [--torch-script PATH]\n",
               problem);
  std::exit(2);
}

int parse_int(const char *flag, const char *text, int lo, int hi) {
  char *end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (!end || *end || v < lo || v > hi)
    usage((std::string(flag) + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
           "], got '" + text + "'")
              .c_str());
  return int(v);
}

std::vector<std::string> split_list(const std::string &s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty())
      out.push_back(item);
  return out;
}

} // namespace

Options parse(int argc, char **argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char * {
      if (i + 1 >= argc)
        usage((a + " needs a value").c_str());
      return argv[++i];
    };
    if (a == "--model") o.model_path = value();
    else if (a == "--runs") o.runs = parse_int("--runs", value(), 1, 1000);
    else if (a == "--baseline-runs") o.baseline_runs = parse_int("--baseline-runs", value(), 1, 100);
    else if (a == "--torch-runs") o.torch_runs = parse_int("--torch-runs", value(), 1, 100);
    else if (a == "--width") o.width = parse_int("--width", value(), 64, 16384);
    else if (a == "--height") o.height = parse_int("--height", value(), 64, 16384);
    else if (a == "--tile") {
      // T (square) or WxH: the engine's tiles need not be square (demosaic/pfadn/engine.h).
      const std::string t = value();
      const std::size_t x = t.find('x');
      o.tile = parse_int("--tile", t.substr(0, x).c_str(), 8, 8192);
      o.tile_height = x == std::string::npos ? o.tile : parse_int("--tile", t.substr(x + 1).c_str(), 8, 8192);
    }
    else if (a == "--threads") {
      o.threads.clear();
      for (const std::string &t : split_list(value()))
        o.threads.push_back(parse_int("--threads", t.c_str(), 1, 256));
    } else if (a == "--tiers") o.tiers = split_list(value());
    else if (a == "--reference") o.reference = true;
    else if (a == "--no-opencv") o.opencv = false;
    else if (a == "--no-torch") o.torch = false;
    else if (a == "--torch-script") o.torch_script = value();
    else usage(("unknown argument '" + a + "'").c_str());
  }
  if (o.width % 2 || o.height % 2)
    usage("--width and --height must be even");
  if (o.tile % 2 || o.tile_height % 2)
    usage("--tile sizes must be even");
  return o;
}

} // namespace pfadn_bench
