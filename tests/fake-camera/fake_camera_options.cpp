#include "fake_camera_options.h"

#include <charconv>
#include <cmath>
#include <functional>
#include <string_view>

#include "capture_settings.h"
#include "scene/render.h"
#include "scene/scene.h"
#include "scene/sensor_region.h"

namespace polar::fake_camera {
namespace {

// GigE Vision bootstrap serial number field: 16 bytes including the terminating NUL.
constexpr std::size_t kMaxSerialLength = 15;
constexpr double kMinFps = 1.0, kMaxFps = 1000.0; // the XML's AcquisitionFrameRate range
constexpr std::uint32_t kMaxJump = 30000;          // below half the 16-bit id space
// PtpOffsetFromMaster is a signed 32-bit register: offset + jitter must stay within it.
constexpr std::int64_t kMaxPtpOffsetNs = 1'000'000'000, kMaxPtpJitterNs = 100'000'000;
constexpr const char *kTriggerLines[] = {"Line0", "Line1", "Line2", "Line3"};

Status bad(std::string_view option, std::string_view value, std::string_view accepted) {
  return Status::error("option --" + std::string(option) + ": '" + std::string(value) + "' is invalid; accepted: " +
                       std::string(accepted));
}

template <typename T> std::optional<T> parse_integer(std::string_view text) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    return std::nullopt;
  return value;
}

std::optional<double> parse_double(std::string_view text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
    return std::nullopt;
  return value;
}

std::string join_scene_names() {
  std::string names;
  for (std::string_view n : scene::scene_names())
    names += (names.empty() ? "" : ", ") + std::string(n);
  return names;
}

bool valid_serial(std::string_view s) {
  if (s.empty() || s.size() > kMaxSerialLength)
    return false;
  for (char c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
          c == '.'))
      return false;
  return true;
}

struct OptionSpec {
  std::string_view name;
  bool takes_value;
  std::function<Status(FakeCameraOptions &, std::string_view)> apply;
};

template <typename T>
Status set_integer(std::string_view option, std::string_view value, T min, T max, T &out) {
  const auto v = parse_integer<T>(value);
  if (!v || *v < min || *v > max)
    return bad(option, value, "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  out = *v;
  return {};
}

Status set_double(std::string_view option, std::string_view value, double min, double max, bool min_open,
                  double &out) {
  const auto v = parse_double(value);
  const auto text = [](double d) {
    std::string s = std::to_string(d);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.')
      s.pop_back();
    return s;
  };
  if (!v || (min_open ? *v <= min : *v < min) || *v > max)
    return bad(option, value,
               std::string("a number in ") + (min_open ? "(" : "[") + text(min) + ", " + text(max) + "]");
  out = *v;
  return {};
}

Status set_lcd(std::string_view option, std::string_view value, const scene::LcdRange &range, double &out) {
  const auto v = parse_double(value);
  if (!v || !range.contains(*v))
    return bad(option, value, "a number in " + range.describe());
  out = *v;
  return {};
}

const std::vector<OptionSpec> &option_specs() {
  static const std::vector<OptionSpec> specs = {
      {"serial", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         if (!valid_serial(v))
           return bad("serial", v, "1 to 15 characters from A-Z a-z 0-9 - _ .");
         o.serial = std::string(v);
         return {};
       }},
      {"interface", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         if (v.empty())
           return bad("interface", v, "a network interface name (e.g. lo) or its IPv4 address");
         o.interface_name = std::string(v);
         return {};
       }},
      {"scene", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         for (std::string_view n : scene::scene_names())
           if (n == v) {
             o.scene = std::string(v);
             return {};
           }
         return bad("scene", v, join_scene_names());
       }},
      {"seed", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_integer<std::uint64_t>("seed", v, 0, (std::uint64_t(1) << 63) - 1, o.seed);
       }},
      {"fps", true, [](FakeCameraOptions &o, std::string_view v) { return set_double("fps", v, kMinFps, kMaxFps, false, o.fps); }},
      {"clock-drift-ppm", true,
       [](FakeCameraOptions &o, std::string_view v) {
         double d = 0;
         Status st = set_double("clock-drift-ppm", v, -1000, 1000, false, d);
         if (st)
           o.clock_drift_ppm = d;
         return st;
       }},
      {"clock-offset-s", true,
       [](FakeCameraOptions &o, std::string_view v) {
         double d = 0;
         Status st = set_double("clock-offset-s", v, 0, 1e9, false, d);
         if (st)
           o.clock_offset_s = d;
         return st;
       }},
      {"trigger-line", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         for (int i = 0; i < 4; ++i)
           if (v == kTriggerLines[i]) {
             o.trigger_line = i;
             return {};
           }
         return bad("trigger-line", v, "Line0, Line1, Line2, Line3 (the line SIGUSR1/SIGUSR2 drive)");
       }},
      {"ptp-lock-s", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_double("ptp-lock-s", v, 0, 3600, false, o.ptp_lock_s); }},
      {"ptp-offset-ns", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_integer<std::int64_t>("ptp-offset-ns", v, -kMaxPtpOffsetNs, kMaxPtpOffsetNs, o.ptp_offset_ns);
       }},
      {"ptp-jitter-ns", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_integer<std::int64_t>("ptp-jitter-ns", v, 0, kMaxPtpJitterNs, o.ptp_jitter_ns);
       }},
      {"ptp-master", false,
       [](FakeCameraOptions &o, std::string_view) -> Status {
         o.ptp_master = true;
         return {};
       }},
      {"ptp-fault-after-s", true,
       [](FakeCameraOptions &o, std::string_view v) {
         double d = 0;
         Status st = set_double("ptp-fault-after-s", v, 0, 86400, false, d);
         if (st)
           o.ptp_fault_after_s = d;
         return st;
       }},
      {"width", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         int w = 0;
         if (Status st = set_integer<int>("width", v, 16, scene::kSensorWidth, w); !st || w % 4 != 0)
           return bad("width", v, "a multiple of 4 in [16, " + std::to_string(scene::kSensorWidth) + "]");
         o.width = w;
         return {};
       }},
      {"height", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         int h = 0;
         if (Status st = set_integer<int>("height", v, 2, scene::kSensorHeight, h); !st || h % 2 != 0)
           return bad("height", v, "a multiple of 2 in [2, " + std::to_string(scene::kSensorHeight) + "]");
         o.height = h;
         return {};
       }},
      {"offset-x", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_integer<int>("offset-x", v, 0, scene::kSensorWidth - 16, o.offset_x);
       }},
      {"offset-y", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_integer<int>("offset-y", v, 0, scene::kSensorHeight - 2, o.offset_y);
       }},
      {"pixel-format", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         if (!pixel_format_code(v))
           return bad("pixel-format", v, pixel_format_code_names());
         o.pixel_format = std::string(v);
         return {};
       }},
      {"lost-ratio", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_double("lost-ratio", v, 0.0, 1.0, false, o.lost_ratio);
       }},
      {"noise", false,
       [](FakeCameraOptions &o, std::string_view) -> Status {
         o.noise = true;
         return {};
       }},
      {"stall-after", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         std::uint64_t n = 0;
         if (Status st = set_integer<std::uint64_t>("stall-after", v, 0, std::uint64_t(1) << 40, n); !st)
           return st;
         o.stall_after = n;
         return {};
       }},
      {"stall-seconds", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_double("stall-seconds", v, 0.0, 3600.0, true, o.stall_seconds);
       }},
      {"frame-id-jump", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         std::uint64_t n = 0;
         if (Status st = set_integer<std::uint64_t>("frame-id-jump", v, 0, std::uint64_t(1) << 40, n); !st)
           return st;
         o.frame_id_jump_after = n;
         return {};
       }},
      {"frame-id-jump-size", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_integer<std::uint32_t>("frame-id-jump-size", v, 1, kMaxJump, o.frame_id_jump_size);
       }},
      {"no-stream-source-port", false,
       [](FakeCameraOptions &o, std::string_view) -> Status {
         o.hide_stream_source_port = true;
         return {};
       }},
      {"lcd-screen", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         if (v.empty())
           return bad("lcd-screen", v, "the directory the screen's screen.txt is written to (tests/fake-camera/README.md)");
         o.lcd_screen_dir = std::string(v);
         return {};
       }},
      {"lcd-alpha-deg", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_lcd("lcd-alpha-deg", v, scene::kLcdAlphaDegRange, o.lcd.alpha_deg); }},
      {"lcd-gamma", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_lcd("lcd-gamma", v, scene::kLcdGammaRange, o.lcd.gamma); }},
      {"lcd-black", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_lcd("lcd-black", v, scene::kLcdBlackRange, o.lcd.black); }},
      {"lcd-gain", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_lcd("lcd-gain", v, scene::kLcdGainRange, o.lcd.gain); }},
      {"lcd-ambient", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_lcd("lcd-ambient", v, scene::kLcdAmbientRange, o.lcd.ambient); }},
      {"polariser-offsets-deg", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         auto offsets = scene::parse_polariser_offsets_deg(v);
         if (!offsets)
           return Status::error("option --polariser-offsets-deg: " + offsets.message());
         o.polariser_offsets_deg = *offsets;
         return {};
       }},
      {"crosstalk", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         const auto c = parse_double(v);
         if (!c || *c < 0.0 || *c >= double(scene::kMaxCrosstalk))
           return bad("crosstalk", v, "a number in [0, 0.5)");
         o.crosstalk = float(*c);
         return {};
       }},
      {"render-threads", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_integer<int>("render-threads", v, 1, 256, o.render_threads); }},
      {"prerender", true,
       [](FakeCameraOptions &o, std::string_view v) { return set_integer<int>("prerender", v, 1, 64, o.prerender); }},
      {"replay", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         if (v.empty())
           return bad("replay", v, "the path of a polard recording (.h5, docs/recording.md)");
         o.replay_path = std::string(v);
         return {};
       }},
      {"replay-once", false,
       [](FakeCameraOptions &o, std::string_view) -> Status {
         o.replay_once = true;
         return {};
       }},
      {"replay-rate", true,
       [](FakeCameraOptions &o, std::string_view v) -> Status {
         if (v != "recorded")
           return bad("replay-rate", v, "recorded (the rate of the recording's host timestamps; --fps F for another)");
         o.replay_rate_recorded = true;
         return {};
       }},
      {"stats", true,
       [](FakeCameraOptions &o, std::string_view v) {
         return set_double("stats", v, 0.0, 3600.0, true, o.stats_interval_s);
       }},
      {"help", false,
       [](FakeCameraOptions &o, std::string_view) -> Status {
         o.help = true;
         return {};
       }},
  };
  return specs;
}

std::string option_names() {
  std::string names;
  for (const auto &s : option_specs())
    names += (names.empty() ? "--" : ", --") + std::string(s.name);
  return names;
}

} // namespace

Result<FakeCameraOptions> parse_fake_camera_options(const std::vector<std::string> &args) {
  FakeCameraOptions o;
  bool seen_stall_seconds = false, seen_jump_size = false, seen_width = false, seen_height = false;
  std::vector<std::string> scene_options; // given, and of no use to a replay
  std::vector<std::string> slave_options;  // given, and of no use to a PTP master
  std::vector<std::string> lcd_options;    // given, and of use to the lcd scene only
  bool seen_prerender = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view arg = args[i];
    if (arg.substr(0, 2) != "--")
      return Status::error("unexpected argument '" + std::string(arg) + "'; options are " + option_names());
    std::string_view name = arg.substr(2);
    std::optional<std::string_view> inline_value;
    if (const auto eq = name.find('='); eq != std::string_view::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const OptionSpec *spec = nullptr;
    for (const auto &s : option_specs())
      if (s.name == name)
        spec = &s;
    if (!spec)
      return Status::error("unknown option '--" + std::string(name) + "'; options are " + option_names());
    std::string_view value;
    if (spec->takes_value) {
      if (inline_value)
        value = *inline_value;
      else if (i + 1 < args.size())
        value = args[++i];
      else
        return Status::error("option --" + std::string(name) + " needs a value");
    } else if (inline_value) {
      return Status::error("option --" + std::string(name) + " takes no value");
    }
    if (Status st = spec->apply(o, value); !st)
      return st;
    seen_stall_seconds |= name == "stall-seconds";
    seen_jump_size |= name == "frame-id-jump-size";
    seen_width |= name == "width";
    seen_height |= name == "height";
    o.offset_given |= name == "offset-x" || name == "offset-y";
    o.pixel_format_given |= name == "pixel-format";
    o.fps_given |= name == "fps";
    seen_prerender |= name == "prerender";
    if (name.substr(0, 4) == "lcd-")
      lcd_options.push_back("--" + std::string(name));
    if (name == "scene" || name == "seed" || name == "noise" || name == "prerender" ||
        name == "polariser-offsets-deg" || name == "crosstalk" || name.substr(0, 4) == "lcd-")
      scene_options.push_back("--" + std::string(name));
    if (name == "ptp-lock-s" || name == "ptp-offset-ns" || name == "ptp-jitter-ns" || name == "ptp-fault-after-s")
      slave_options.push_back("--" + std::string(name));
  }
  o.window_given = seen_width || seen_height;
  if (o.help)
    return o;
  if (o.serial.empty())
    return Status::error("option --serial is required (1 to 15 characters from A-Z a-z 0-9 - _ .)");
  if (seen_stall_seconds && !o.stall_after)
    return Status::error("option --stall-seconds needs --stall-after N (the frame count after which to stall)");
  if (seen_jump_size && !o.frame_id_jump_after)
    return Status::error("option --frame-id-jump-size needs --frame-id-jump N (the frame count after which to jump)");
  if (o.replay_path.empty() && (o.replay_once || o.replay_rate_recorded))
    return Status::error(std::string("option --") + (o.replay_once ? "replay-once" : "replay-rate") +
                         " needs --replay FILE (the recording to serve)");
  if (!o.replay_path.empty() && !scene_options.empty())
    return Status::error("option " + scene_options.front() +
                         " has no effect with --replay (the frames are the recording's, not a scene's)");
  if (o.scene == "lcd" && o.lcd_screen_dir.empty())
    return Status::error("option --scene lcd needs --lcd-screen DIR (the directory of the screen's screen.txt; "
                         "tests/fake-camera/README.md)");
  if (o.scene != "lcd" && !lcd_options.empty())
    return Status::error("option " + lcd_options.front() + " is for --scene lcd only (the scene is " + o.scene + ")");
  if (o.scene == "lcd" && seen_prerender)
    return Status::error("option --prerender cannot be used with --scene lcd: what the screen shows changes, so "
                         "frames cannot be rendered once and served again");
  if (o.ptp_master && !slave_options.empty())
    return Status::error("option " + slave_options.front() +
                         " has no effect with --ptp-master (a master is Master at once and is the time reference)");
  if (o.replay_rate_recorded && o.fps_given)
    return Status::error("options --fps and --replay-rate recorded: give one rate, not both");
  if (seen_width != seen_height)
    return Status::error(std::string("option --") + (seen_width ? "width" : "height") + " needs --" +
                         (seen_width ? "height" : "width") + " too (the initial window is given as a pair)");
  if (o.offset_x + o.width > scene::kSensorWidth)
    return Status::error("options --offset-x " + std::to_string(o.offset_x) + " --width " + std::to_string(o.width) +
                         " exceed the sensor width " + std::to_string(scene::kSensorWidth) +
                         "; accepted: offset-x + width <= " + std::to_string(scene::kSensorWidth));
  if (o.offset_y + o.height > scene::kSensorHeight)
    return Status::error("options --offset-y " + std::to_string(o.offset_y) + " --height " +
                         std::to_string(o.height) + " exceed the sensor height " +
                         std::to_string(scene::kSensorHeight) +
                         "; accepted: offset-y + height <= " + std::to_string(scene::kSensorHeight));
  return o;
}

std::string fake_camera_usage() {
  std::string u;
  u += "Usage: polar-fake-camera --serial S [options]\n"
       "Serves one fake GigE Vision polarization camera (IMX250MZR-like, 2448x2048) on a local\n"
       "interface through Aravis' ArvGvFakeCamera until SIGTERM/SIGINT. Frames show a synthetic\n"
       "scene with known ground truth; frame id F carries scene frame index (F - 65401) mod 65535\n"
       "(see tests/fake-camera/frame_index.h). Aravis discovers it as Aravis-Fake-<serial>.\n\n"
       "  --serial S              DeviceSerialNumber, 1-15 characters [A-Za-z0-9._-] (required)\n"
       "  --interface NAME        network interface name or IPv4 address (default lo)\n"
       "  --scene NAME            synthetic scene (default spheres):\n";
  std::string scenes = scene::describe_scenes();
  std::size_t start = 0;
  while (start < scenes.size()) {
    const std::size_t end = scenes.find('\n', start);
    u += "                            " + scenes.substr(start, end - start) + "\n";
    if (end == std::string::npos)
      break;
    start = end + 1;
  }
  u += "  --seed N                scene seed (default 0)\n"
       "  --fps F                 frame rate in [1, 1000] (default 10); AcquisitionFrameRate sets it later\n"
       "  --clock-drift-ppm D     the device clock (frame timestamps) runs D ppm fast, in [-1000, 1000]\n"
       "  --clock-offset-s S      and reads S seconds when the camera starts, in [0, 1e9] (either option\n"
       "                          replaces the host's clock, the default; the start is printed)\n"
       "  --trigger-line LINE     the line SIGUSR1 (rising edge) and SIGUSR2 (falling edge) drive:\n"
       "                          Line0 (default), Line1, Line2, Line3 (TriggerSource selects it)\n"
       "  --ptp-lock-s S          PTP (PtpEnable): Listening, Uncalibrated, then Slave S seconds after\n"
       "                          it is enabled, in [0, 3600] (default 2)\n"
       "  --ptp-offset-ns N       in Slave the clock is host CLOCK_REALTIME + N ns, N in [-1e9, 1e9] (default 0)\n"
       "  --ptp-jitter-ns J       plus a uniform jitter in [-J, J] ns per frame (from --seed), J in [0, 1e8]\n"
       "  --ptp-master            the camera is the PTP master: Master once enabled, clock CLOCK_REALTIME\n"
       "  --ptp-fault-after-s T   Faulty T seconds after reaching Slave, in [0, 86400]; the clock then\n"
       "                          free-runs from where it was (drifting as --clock-drift-ppm says)\n"
       "  --width W --height H    initial window (default the full 2448x2048); W multiple of 4, H of 2\n"
       "  --offset-x X --offset-y Y  initial window offset (default 0 0); odd values shift the mosaic phase\n"
       "  --pixel-format NAME     initial PixelFormat (default Mono8): " +
       pixel_format_code_names() +
       "\n"
       "  --noise                 add shot and read noise (IMX250MZR full well, keyed by the seed)\n"
       "  --lost-ratio P          drop each stream packet with probability P in [0, 1] (default 0)\n"
       "  --stall-after N         after N frames stop sending for --stall-seconds (default 5) seconds\n"
       "  --stall-seconds S       length of that stall, in (0, 3600]\n"
       "  --frame-id-jump N       after N frames skip --frame-id-jump-size (default 1000) frame ids once\n"
       "  --frame-id-jump-size K  ids skipped by that jump, in [1, 30000]\n"
       "  --no-stream-source-port leave register SCSP0 (stream source port) at 0, like cameras without it\n"
       "  --lcd-screen DIR        with --scene lcd (required there): the screen shows what DIR/screen.txt\n"
       "                          says; the camera acknowledges each version in DIR/shown.txt (README)\n"
       "  --lcd-alpha-deg A       the screen's polarisation angle in screen coordinates, [-180, 180] (30)\n"
       "  --lcd-gamma G           screen response p^G, G in [0.1, 10] (default 2.2)\n"
       "  --lcd-black B           black level relative to white, [0, 0.99] (default 0.02)\n"
       "  --lcd-gain K            S0 of a white screen pixel, (0, 4] (default 0.8)\n"
       "  --lcd-ambient M         unpolarised ambient S0 everywhere, [0, 1] (default 0.05)\n"
       "  --polariser-offsets-deg a,b,c,d  degrees added to the 0/45/90/135 filters' axes, each in\n"
       "                          [-45, 45] (default 0,0,0,0)\n"
       "  --crosstalk C           each noise-free pixel becomes (1-C) v + C/4 * its 4 neighbours (the\n"
       "                          mean of those in the window at its edges), C in [0, 0.5) (default 0)\n"
       "  --render-threads N      threads rendering each frame (default: CPU count, at most 8)\n"
       "  --prerender N           render N frames once (each the first time it is sent), then serve\n"
       "                          copies in a loop: frame index i shows scene frame i mod N [1, 64]\n"
       "  --replay FILE           serve the frames of a polard recording (docs/recording.md) in a loop:\n"
       "                          frame index i shows recorded frame i mod N, in the recorded size,\n"
       "                          pixel format and mosaic phase (given ones that differ are refused)\n"
       "  --replay-once           serve each recorded frame once, then stop sending (and say so)\n"
       "  --replay-rate recorded  at the recording's mean rate (its host timestamps; the default\n"
       "                          with --replay unless --fps F is given)\n"
       "  --stats S               print frame statistics every S seconds\n"
       "  --help                  this text\n"
       "Prints 'polar-fake-camera: serving Aravis-Fake-<serial> on <address>' when ready.\n"
       "Exit status: 0 after SIGTERM/SIGINT, 2 for bad options, 3 if the camera cannot be served.\n";
  return u;
}

} // namespace polar::fake_camera
