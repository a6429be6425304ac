// polar-fake-camera: serves one fake GigE Vision polarization camera until SIGTERM/SIGINT.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <glib-unix.h>
#include <glib.h>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fake_camera.h"
#include "fake_camera_options.h"
#include "genicam_xml.h"
#include "recording_replay.h"
#include "scene/lcd_scene.h"
#include "scene/lcd_screen_link.h"
#include "scene/scene.h"

namespace {

using polar::fake_camera::FakeCamera;

constexpr int kExitBadOptions = 2;
constexpr int kExitCannotServe = 3;

gboolean quit_on_signal(gpointer loop) {
  g_main_loop_quit(static_cast<GMainLoop *>(loop));
  return G_SOURCE_REMOVE;
}

struct StatsPrinter {
  FakeCamera *camera;
  double interval_s;
  bool replay;
  std::uint64_t last_produced = 0;
  std::uint64_t last_sent = 0;
  std::uint64_t last_triggers = 0; // accepted + rejected + overlapped
};

gboolean print_stats(gpointer data) {
  auto *p = static_cast<StatsPrinter *>(data);
  const auto s = p->camera->stats();
  const std::uint64_t triggers = s.triggers_accepted + s.triggers_rejected + s.triggers_overlapped;
  if (s.frames_produced == p->last_produced && triggers == p->last_triggers)
    return G_SOURCE_CONTINUE; // idle: nothing to report (a rejected trigger is news)
  std::printf("polar-fake-camera: %.1f fps produced, %.1f fps sent, last index %llu, render %.1f ms, %llu failed, "
              "%d pre-rendered",
              double(s.frames_produced - p->last_produced) / p->interval_s,
              double(s.frames_sent - p->last_sent) / p->interval_s, static_cast<unsigned long long>(s.last_index),
              s.last_render_ms, static_cast<unsigned long long>(s.frames_failed), s.prerendered);
  if (p->replay) // render = read + encode; a wait = a frame not read ahead in time
    std::printf(", %llu replay waits", static_cast<unsigned long long>(s.replay_waits));
  std::printf(", triggers %llu accepted %llu rejected %llu overlapped\n",
              static_cast<unsigned long long>(s.triggers_accepted), static_cast<unsigned long long>(s.triggers_rejected),
              static_cast<unsigned long long>(s.triggers_overlapped));
  std::fflush(stdout);
  p->last_produced = s.frames_produced;
  p->last_sent = s.frames_sent;
  p->last_triggers = triggers;
  return G_SOURCE_CONTINUE;
}

// --prerender N: says once (again after a change of settings) when all N frames are kept,
// so that a bench can start measuring when the camera only copies.
struct PrerenderWatch {
  FakeCamera *camera;
  int frames;
  bool announced = false;
};

gboolean watch_prerender(gpointer data) {
  auto *w = static_cast<PrerenderWatch *>(data);
  const int kept = w->camera->stats().prerendered;
  if (kept < w->frames) {
    w->announced = false;
  } else if (!w->announced) {
    std::printf("polar-fake-camera: %d frames pre-rendered, now served from memory\n", w->frames);
    std::fflush(stdout);
    w->announced = true;
  }
  return G_SOURCE_CONTINUE;
}

} // namespace

int main(int argc, char **argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  auto options = polar::fake_camera::parse_fake_camera_options(args);
  if (!options) {
    std::fprintf(stderr, "polar-fake-camera: %s\nRun 'polar-fake-camera --help' for the options.\n",
                 options.message().c_str());
    return kExitBadOptions;
  }
  if (options->help) {
    std::fputs(polar::fake_camera::fake_camera_usage().c_str(), stdout);
    return 0;
  }

  if (polar::Status st = polar::fake_camera::check_interface(options->interface_name); !st) {
    std::fprintf(stderr, "polar-fake-camera: %s\n", st.message().c_str());
    return kExitBadOptions;
  }

  // --replay: the recording is opened and checked before serving, so a missing or hostile
  // file is a bad option (exit 2) with the reason, not a camera that sends black frames.
  std::unique_ptr<polar::fake_camera::RecordingReplay> replay;
  if (!options->replay_path.empty()) {
    auto opened = polar::fake_camera::RecordingReplay::open(options->replay_path, !options->replay_once);
    if (!opened) {
      std::fprintf(stderr, "polar-fake-camera: %s\n", opened.message().c_str());
      return kExitBadOptions;
    }
    if (polar::Status st = polar::fake_camera::fit_options_to_replay(*options, (*opened)->info()); !st) {
      std::fprintf(stderr, "polar-fake-camera: %s\n", st.message().c_str());
      return kExitBadOptions;
    }
    std::printf("polar-fake-camera: %s\n", polar::fake_camera::describe_replay((*opened)->info(), *options).c_str());
    replay = std::move(*opened);
  }

  // --scene lcd: the screen directory is checked now (a bad one is a bad option), and a
  // screen.txt already there is shown from the first frame.
  std::unique_ptr<polar::scene::Scene> scene;
  std::optional<polar::scene::LcdScreenLink> screen;
  if (options->scene == "lcd") {
    auto lcd = polar::scene::make_lcd_scene({.name = "lcd", .seed = options->seed}, options->lcd);
    if (!lcd) {
      std::fprintf(stderr, "polar-fake-camera: %s\n", lcd.message().c_str());
      return kExitBadOptions;
    }
    auto link = polar::scene::LcdScreenLink::open(**lcd, options->lcd_screen_dir);
    if (!link) {
      std::fprintf(stderr, "polar-fake-camera: option --lcd-screen: %s\n", link.message().c_str());
      return kExitBadOptions;
    }
    if (polar::Status st = link->poll(0); !st)
      std::fprintf(stderr, "polar-fake-camera: lcd screen: %s\n", st.message().c_str());
    screen = std::move(*link);
    scene = std::move(*lcd);
  } else {
    auto made = polar::scene::make_scene({.name = options->scene, .seed = options->seed});
    if (!made) {
      std::fprintf(stderr, "polar-fake-camera: %s\n", made.message().c_str());
      return kExitBadOptions;
    }
    scene = std::move(*made);
  }

  auto camera = FakeCamera::start(*options, *scene, std::string(polar::fake_camera::kGenicamXml), std::move(replay),
                                  std::move(screen));
  if (!camera) {
    std::fprintf(stderr, "polar-fake-camera: %s\n", camera.message().c_str());
    return kExitCannotServe;
  }

  GMainLoop *loop = g_main_loop_new(nullptr, FALSE);
  g_unix_signal_add(SIGTERM, quit_on_signal, loop);
  g_unix_signal_add(SIGINT, quit_on_signal, loop);
  StatsPrinter printer{camera->get(), options->stats_interval_s, !options->replay_path.empty()};
  if (options->stats_interval_s > 0)
    g_timeout_add(guint(options->stats_interval_s * 1000), print_stats, &printer);
  PrerenderWatch prerender{camera->get(), options->prerender};
  if (options->prerender > 0)
    g_timeout_add(100, watch_prerender, &prerender);

  // Before "serving": whoever waits for that line can read this one already.
  const std::string clock = (*camera)->describe_clock();
  for (std::size_t start = 0; start < clock.size();) { // one line each: the free-running clock, PTP
    const std::size_t end = std::min(clock.find('\n', start), clock.size());
    std::printf("polar-fake-camera: %s\n", clock.substr(start, end - start).c_str());
    start = end + 1;
  }
  if (options->replay_path.empty())
    std::printf("polar-fake-camera: serving %s on %s (interface %s, scene %s, seed %llu)\n",
                (*camera)->device_id().c_str(), (*camera)->address().c_str(), options->interface_name.c_str(),
                options->scene.c_str(), static_cast<unsigned long long>(options->seed));
  else
    std::printf("polar-fake-camera: serving %s on %s (interface %s, replay %s)\n", (*camera)->device_id().c_str(),
                (*camera)->address().c_str(), options->interface_name.c_str(), options->replay_path.c_str());
  std::fflush(stdout);

  g_main_loop_run(loop);

  const auto stats = (*camera)->stats();
  camera->reset();
  g_main_loop_unref(loop);
  std::printf("polar-fake-camera: stopped after %llu frames\n",
              static_cast<unsigned long long>(stats.frames_produced));
  return 0;
}
