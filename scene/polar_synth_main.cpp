// polar-synth: renders one frame of a synthetic polarization scene to files — the raw
// IMX250MZR mosaic as a PNG (in the mosaic phase of the requested sensor region) and the
// ground truth S0/AoLP/DoLP as 32-bit float TIFFs — for tests, demos and offline work.
#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/pixel_format.h"
#include "scene/lcd_scene.h"
#include "scene/lcd_screen_link.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace {

using polar::Status;
using polar::scene::SensorRegion;

constexpr int kUsageError = 2;

std::string usage() {
  std::string names;
  for (std::string_view n : polar::scene::scene_names())
    names += (names.empty() ? "" : "|") + std::string(n);
  return "usage: polar-synth --scene " + names +
         " --output-dir DIR [options]\n"
         "\n"
         "Renders one frame of a synthetic polarization scene: DIR/mosaic.png (8- or 16-bit IMX250MZR\n"
         "mosaic, row 0 of the sensor = 90 45, row 1 = 135 0, in the phase of the chosen region) and\n"
         "DIR/truth_s0.tiff, truth_aolp.tiff, truth_dolp.tiff (32-bit float ground truth per pixel:\n"
         "S0 normalised so that I_theta = 0.5*S0*(1+DoLP*cos(2(AoLP-theta))) <= 1, AoLP in radians\n"
         "in [-pi/2, pi/2), DoLP in [0, 1]).\n"
         "\n"
         "options:\n"
         "  --scene NAME          scene to render (required)\n"
         "  --output-dir DIR      where to write the files (created if missing; required)\n"
         "  --seed N              scene seed (default 0)\n"
         "  --frame K             frame index; objects move and polarization rotates with it (default 0)\n"
         "  --width W --height H  region size (default: the rest of the sensor after the offsets)\n"
         "  --offset-x X --offset-y Y   region offset on the sensor (default 0 0)\n"
         "  --reverse-x --reverse-y     mirror the region as a camera's ReverseX/ReverseY does\n"
         "  --sensor-width W --sensor-height H   sensor size (default 2448 2048)\n"
         "  --bits 8|16           PNG depth (default 8)\n"
         "  --scale F             exposure/gain factor applied to I_theta (default 1)\n"
         "  --noise               add shot + read noise (Gaussian approximation)\n"
         "  --full-well E         electrons at full scale, for --noise (default 10500)\n"
         "  --read-noise E        read noise in electrons, for --noise (default 2.5)\n"
         "  --noise-seed N        noise seed (default: the scene seed)\n"
         "  --polariser-offsets-deg a,b,c,d   degrees added to the 0/45/90/135 filters' axes, each in\n"
         "                        [-45, 45] (default 0,0,0,0; never in the truth)\n"
         "  --crosstalk C         each noise-free pixel becomes (1-C) v + C/4 * its 4 neighbours (at the\n"
         "                        region's edges the mean of those that exist), C in [0, 0.5) (default 0)\n"
         "  --lcd-screen DIR      with --scene lcd (required there): render what DIR/screen.txt says the\n"
         "                        screen shows (the fake camera's protocol, tests/fake-camera/README.md);\n"
         "                        without screen.txt the screen is off\n"
         "  --lcd-alpha-deg A     the screen's polarisation angle, degrees in [-180, 180] (default 30)\n"
         "  --lcd-gamma G         screen response exponent in [0.1, 10] (default 2.2)\n"
         "  --lcd-black B         emission of a black pixel relative to white, in [0, 0.99] (default 0.02)\n"
         "  --lcd-gain K          S0 of a white pixel, in (0, 4] (default 0.8)\n"
         "  --lcd-ambient M       unpolarised ambient S0, in [0, 1] (default 0.05)\n"
         "  --bench N             also time N renders of consecutive frames and print ms per frame\n"
         "  --list-scenes         print the scenes and exit\n"
         "  --help                print this text and exit\n"
         "\n"
         "scenes:\n" +
         polar::scene::describe_scenes();
}

struct UsageError {
  std::string message;
};

template <typename T> T parse_number(std::string_view flag, std::string_view text, T lo, T hi, const char *what) {
  T value{};
  const char *end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || value < lo || value > hi)
    throw UsageError{std::string(flag) + ": '" + std::string(text) + "' is not " + what};
  return value;
}

float parse_float(std::string_view flag, std::string_view text, float lo, const char *what) {
  std::string s(text);
  char *end = nullptr;
  const float v = std::strtof(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || v < lo)
    throw UsageError{std::string(flag) + ": '" + s + "' is not " + what};
  return v;
}

struct Options {
  std::string scene;
  std::string output_dir;
  std::uint64_t seed = 0;
  std::uint64_t frame = 0;
  std::optional<int> width, height;
  int offset_x = 0, offset_y = 0;
  bool reverse_x = false, reverse_y = false;
  int sensor_width = polar::scene::kSensorWidth;
  int sensor_height = polar::scene::kSensorHeight;
  int bits = 8;
  float scale = 1.0f;
  bool noise = false;
  float full_well = 10500.0f;
  float read_noise = 2.5f;
  std::optional<std::uint64_t> noise_seed;
  std::array<float, 4> polariser_offsets_deg{};
  float crosstalk = 0.0f;
  std::string lcd_screen;
  polar::scene::LcdSettings lcd;
  std::vector<std::string> lcd_options_given;
  int bench = 0;
  bool help = false;
  bool list = false;
};

Options parse_args(int argc, char **argv) {
  Options o;
  constexpr int kMaxSide = polar::scene::kMaxSensorSide;
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= argc)
        throw UsageError{std::string(flag) + " needs a value"};
      return argv[++i];
    };
    if (flag == "--help" || flag == "-h")
      o.help = true;
    else if (flag == "--list-scenes")
      o.list = true;
    else if (flag == "--scene")
      o.scene = value();
    else if (flag == "--output-dir")
      o.output_dir = value();
    else if (flag == "--seed")
      o.seed = parse_number<std::uint64_t>(flag, value(), 0, UINT64_MAX, "a non-negative integer");
    else if (flag == "--frame")
      o.frame = parse_number<std::uint64_t>(flag, value(), 0, UINT64_MAX, "a non-negative integer");
    else if (flag == "--width")
      o.width = parse_number<int>(flag, value(), 1, kMaxSide, "an integer in [1, 16384]");
    else if (flag == "--height")
      o.height = parse_number<int>(flag, value(), 1, kMaxSide, "an integer in [1, 16384]");
    else if (flag == "--offset-x")
      o.offset_x = parse_number<int>(flag, value(), 0, kMaxSide, "an integer in [0, 16384]");
    else if (flag == "--offset-y")
      o.offset_y = parse_number<int>(flag, value(), 0, kMaxSide, "an integer in [0, 16384]");
    else if (flag == "--reverse-x")
      o.reverse_x = true;
    else if (flag == "--reverse-y")
      o.reverse_y = true;
    else if (flag == "--sensor-width")
      o.sensor_width = parse_number<int>(flag, value(), 2, kMaxSide, "an integer in [2, 16384]");
    else if (flag == "--sensor-height")
      o.sensor_height = parse_number<int>(flag, value(), 2, kMaxSide, "an integer in [2, 16384]");
    else if (flag == "--bits") {
      o.bits = parse_number<int>(flag, value(), 8, 16, "8 or 16");
      if (o.bits != 8 && o.bits != 16)
        throw UsageError{"--bits: '" + std::to_string(o.bits) + "' is not 8 or 16"};
    } else if (flag == "--scale") {
      o.scale = parse_float(flag, value(), 0.0f, "a number > 0");
      if (o.scale <= 0.0f)
        throw UsageError{"--scale: '" + std::string(argv[i]) + "' is not a number > 0"};
    } else if (flag == "--noise")
      o.noise = true;
    else if (flag == "--full-well") {
      o.full_well = parse_float(flag, value(), 0.0f, "a number > 0");
      if (o.full_well <= 0.0f)
        throw UsageError{"--full-well: '" + std::string(argv[i]) + "' is not a number > 0"};
    } else if (flag == "--read-noise")
      o.read_noise = parse_float(flag, value(), 0.0f, "a number >= 0");
    else if (flag == "--noise-seed")
      o.noise_seed = parse_number<std::uint64_t>(flag, value(), 0, UINT64_MAX, "a non-negative integer");
    else if (flag == "--polariser-offsets-deg") {
      auto offsets = polar::scene::parse_polariser_offsets_deg(value());
      if (!offsets)
        throw UsageError{std::string(flag) + ": " + offsets.message()};
      o.polariser_offsets_deg = *offsets;
    } else if (flag == "--crosstalk") {
      o.crosstalk = parse_float(flag, value(), 0.0f, "a number in [0, 0.5)");
      if (o.crosstalk >= polar::scene::kMaxCrosstalk)
        throw UsageError{"--crosstalk: '" + std::string(argv[i]) + "' is not a number in [0, 0.5)"};
    } else if (flag == "--lcd-screen") {
      o.lcd_screen = value();
      if (o.lcd_screen.empty())
        throw UsageError{"--lcd-screen: '' is not a directory"};
    } else if (flag == "--lcd-alpha-deg" || flag == "--lcd-gamma" || flag == "--lcd-black" || flag == "--lcd-gain" ||
               flag == "--lcd-ambient") {
      using namespace polar::scene;
      const std::string_view text = value();
      const struct {
        std::string_view flag;
        double *field;
        LcdRange range;
      } lcd_flags[] = {{"--lcd-alpha-deg", &o.lcd.alpha_deg, kLcdAlphaDegRange},
                       {"--lcd-gamma", &o.lcd.gamma, kLcdGammaRange},
                       {"--lcd-black", &o.lcd.black, kLcdBlackRange},
                       {"--lcd-gain", &o.lcd.gain, kLcdGainRange},
                       {"--lcd-ambient", &o.lcd.ambient, kLcdAmbientRange}};
      for (const auto &f : lcd_flags)
        if (f.flag == flag) {
          const std::string t(text);
          char *end = nullptr;
          const double v = t.empty() ? NAN : std::strtod(t.c_str(), &end);
          if (t.empty() || end != t.c_str() + t.size() || !f.range.contains(v))
            throw UsageError{std::string(flag) + ": '" + t + "' is not a number in " + f.range.describe()};
          *f.field = v;
        }
      o.lcd_options_given.push_back(std::string(flag));
    } else if (flag == "--bench")
      o.bench = parse_number<int>(flag, value(), 1, 100000, "an integer in [1, 100000]");
    else
      throw UsageError{"unknown argument '" + std::string(flag) + "'"};
  }
  if (o.help || o.list)
    return o;
  if (o.scene.empty())
    throw UsageError{"--scene is required"};
  if (o.output_dir.empty())
    throw UsageError{"--output-dir is required"};
  if (o.scene == "lcd" && o.lcd_screen.empty())
    throw UsageError{"--scene lcd needs --lcd-screen DIR (the directory of screen.txt)"};
  if (o.scene != "lcd" && !o.lcd_screen.empty())
    throw UsageError{"--lcd-screen is for --scene lcd only"};
  if (o.scene != "lcd" && !o.lcd_options_given.empty())
    throw UsageError{o.lcd_options_given.front() + " is for --scene lcd only"};
  return o;
}

// Quantises through the same encoder the fake camera uses, then wraps the bytes for OpenCV.
cv::Mat to_png_image(const polar::ImageF &mosaic, int bits) {
  const auto format = polar::find_pixel_format(bits == 8 ? "Mono8" : "Mono16");
  std::vector<std::uint8_t> bytes;
  polar::encode_mosaic(**format, mosaic, bytes);
  cv::Mat image(mosaic.height(), mosaic.width(), bits == 8 ? CV_8UC1 : CV_16UC1);
  std::memcpy(image.data, bytes.data(), bytes.size()); // little-endian 16-bit, as on x86/arm64
  return image;
}

Status write_image(const std::filesystem::path &path, const cv::Mat &image) {
  try {
    if (cv::imwrite(path.string(), image))
      return {};
  } catch (const cv::Exception &e) {
    return Status::error("cannot write " + path.string() + ": " + e.what());
  }
  return Status::error("cannot write " + path.string());
}

cv::Mat wrap(const polar::ImageF &plane) {
  return cv::Mat(plane.height(), plane.width(), CV_32FC1, const_cast<float *>(plane.data()));
}

// The scene to render; for lcd, with the screen state DIR/screen.txt describes now.
polar::Result<std::unique_ptr<polar::scene::Scene>> build_scene(const Options &o, std::string &screen_note) {
  const polar::scene::SceneConfig config{
      .name = o.scene, .seed = o.seed, .sensor_width = o.sensor_width, .sensor_height = o.sensor_height};
  if (o.scene != "lcd")
    return polar::scene::make_scene(config);
  auto lcd = polar::scene::make_lcd_scene(config, o.lcd);
  if (!lcd)
    return lcd.status();
  auto link = polar::scene::LcdScreenLink::open(**lcd, o.lcd_screen);
  if (!link)
    return Status::error("--lcd-screen: " + link.message());
  if (Status st = link->poll(0); !st)
    return Status::error("--lcd-screen: " + st.message());
  screen_note = (*lcd)->state_at(0)
                    ? " screen version " + std::to_string(link->loaded_version())
                    : " screen off (no screen.txt)";
  return std::unique_ptr<polar::scene::Scene>(std::move(*lcd));
}

int run(const Options &o) {
  std::string screen_note;
  auto scene = build_scene(o, screen_note);
  if (!scene) {
    std::cerr << "polar-synth: " << scene.message() << "\n";
    return kUsageError;
  }
  SensorRegion region;
  region.offset_x = o.offset_x;
  region.offset_y = o.offset_y;
  region.width = o.width.value_or(o.sensor_width - o.offset_x);
  region.height = o.height.value_or(o.sensor_height - o.offset_y);
  region.reverse_x = o.reverse_x;
  region.reverse_y = o.reverse_y;
  if (Status st = region.validate(o.sensor_width, o.sensor_height); !st) {
    // The message names the region field ("region offset_x=..."); name the flag too.
    std::string flag = "--width/--height/--offset-x/--offset-y";
    for (const char *field : {"width", "height", "offset_x", "offset_y"})
      if (st.message().rfind(std::string("region ") + field + "=", 0) == 0) {
        flag = std::string("--") + field;
        std::replace(flag.begin(), flag.end(), '_', '-');
      }
    std::cerr << "polar-synth: " << flag << ": " << st.message() << " (sensor " << o.sensor_width << "x"
              << o.sensor_height << ")\n";
    return kUsageError;
  }
  polar::scene::Exposure exposure;
  exposure.scale = o.scale;
  exposure.imperfections.polariser_offsets_deg = o.polariser_offsets_deg;
  exposure.imperfections.crosstalk = o.crosstalk;
  if (o.noise)
    exposure.noise = polar::scene::NoiseModel{o.full_well, o.read_noise, o.noise_seed.value_or(o.seed)};

  polar::ImageF mosaic;
  polar::scene::Truth truth;
  if (Status st = polar::scene::render_frame(**scene, o.frame, region, exposure, mosaic, &truth); !st) {
    std::cerr << "polar-synth: " << st.message() << "\n";
    return kUsageError;
  }

  std::error_code ec;
  const std::filesystem::path dir(o.output_dir);
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::cerr << "polar-synth: cannot create --output-dir " << dir << ": " << ec.message() << "\n";
    return 1;
  }
  for (auto [name, image] : {std::pair{"mosaic.png", to_png_image(mosaic, o.bits)},
                             std::pair{"truth_s0.tiff", wrap(truth.s0)}, std::pair{"truth_aolp.tiff", wrap(truth.aolp)},
                             std::pair{"truth_dolp.tiff", wrap(truth.dolp)}}) {
    if (Status st = write_image(dir / name, image); !st) {
      std::cerr << "polar-synth: " << st.message() << "\n";
      return 1;
    }
  }
  std::cout << "scene " << o.scene << " seed " << o.seed << " frame " << o.frame << " region "
            << region.describe() << " phase " << region.phase().name() << screen_note << " -> " << dir.string()
            << "\n";

  if (o.bench > 0) {
    // CPU time of this thread (the renderer is single-threaded here), so that other
    // load on a shared machine does not inflate the figure; wall time alongside.
    auto cpu_ms = [] {
      timespec ts{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
    };
    auto time_ms = [&](polar::scene::Truth *t, double &wall) {
      const auto start = std::chrono::steady_clock::now();
      const double cpu_start = cpu_ms();
      for (int k = 0; k < o.bench; ++k)
        (void)polar::scene::render_frame(**scene, o.frame + std::uint64_t(k), region, exposure, mosaic, t);
      wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() / o.bench;
      return (cpu_ms() - cpu_start) / o.bench;
    };
    double wall_truth = 0.0, wall_mosaic = 0.0;
    const double with_truth = time_ms(&truth, wall_truth);
    const double mosaic_only = time_ms(nullptr, wall_mosaic);
    std::printf("bench %s %dx%d%s, 1 thread, CPU ms/frame (wall): truth+mosaic %.2f (%.2f), mosaic only %.2f "
                "(%.2f)\n",
                o.scene.c_str(), region.width, region.height, o.noise ? " noise" : "", with_truth, wall_truth,
                mosaic_only, wall_mosaic);
  }
  return 0;
}

} // namespace

int main(int argc, char **argv) {
  Options options;
  try {
    options = parse_args(argc, argv);
  } catch (const UsageError &e) {
    std::cerr << "polar-synth: " << e.message << "\n(run polar-synth --help for usage)\n";
    return kUsageError;
  }
  if (options.help) {
    std::cout << usage();
    return 0;
  }
  if (options.list) {
    std::cout << polar::scene::describe_scenes();
    return 0;
  }
  return run(options);
}
