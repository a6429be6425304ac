// What one live-view picture costs the web view's encoder thread (daemon/web/view_tap.h),
// stage by stage: the view frame (downscale or copy of the published planes) and the JPEG
// of each view (views/view_pictures.h), at the demo's frame size and the sensor's full
// size, medians over repeats, with the share of one core each costs at [http] view_fps.
//
//   polar-web-pictures-bench [--repeats N] [--fps F] [--quality Q]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "polar/v1/frame.pb.h"
#include "views/view_pictures.h"
#include "web/view_tap.h"

namespace {

using Clock = std::chrono::steady_clock;

// Smooth planes with edges, like a scene (noise would make JPEG slower than any camera does).
polar::PolarPlanes scene_planes(int w, int h) {
  polar::PolarPlanes p;
  p.s0 = polar::ImageF(w, h);
  p.s1 = polar::ImageF(w, h);
  p.s2 = polar::ImageF(w, h);
  p.aolp = polar::ImageF(w, h);
  p.dolp = polar::ImageF(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = double(x) / w, v = double(y) / h;
      const double r = std::hypot(u - 0.5, v - 0.5);
      const float s0 = float(0.2 + 0.6 * u * v + (r < 0.3 ? 0.2 : 0.0));
      const float dolp = float(r < 0.3 ? 0.8 * (0.3 - r) / 0.3 : 0.05 * v);
      const float aolp = float(std::atan2(v - 0.5, u - 0.5) / 2);
      p.s0.at(x, y) = s0;
      p.dolp.at(x, y) = dolp;
      p.aolp.at(x, y) = aolp;
      p.s1.at(x, y) = s0 * dolp * std::cos(2 * aolp);
      p.s2.at(x, y) = s0 * dolp * std::sin(2 * aolp);
    }
  return p;
}

template <typename F> double median_ms(int repeats, F &&f) {
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::nth_element(ms.begin(), ms.begin() + std::ptrdiff_t(ms.size() / 2), ms.end());
  return ms[ms.size() / 2];
}

} // namespace

int main(int argc, char **argv) {
  int repeats = 15, quality = 80;
  double fps = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc)
      repeats = std::max(1, std::atoi(argv[++i]));
    else if (a == "--fps" && i + 1 < argc)
      fps = std::atof(argv[++i]);
    else if (a == "--quality" && i + 1 < argc)
      quality = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: polar-web-pictures-bench [--repeats N] [--fps F] [--quality Q]\n");
      return 2;
    }
  }
  std::printf("one live-view picture on the encoder thread: medians of %d, JPEG quality %d; "
              "'core' = share of one core at %.0f pictures/s\n\n",
              repeats, quality, fps);
  std::printf("%-10s %-6s %-10s %10s %8s\n", "frame", "factor", "stage", "ms", "core");
  for (auto [w, h] : {std::pair{1224, 1024}, std::pair{2448, 2048}}) {
    const polar::PolarPlanes planes = scene_planes(w, h);
    polar::v1::FrameHeader header;
    const int factor = polar::web::view_downscale_for(0, w);
    // Fresh storage every time (page faults included) against the tap's reused storage.
    polar::Result<polar::web::ViewFrame> fresh = polar::Status::error("not made");
    const double make = median_ms(repeats, [&] { fresh = polar::web::make_view_frame(header, planes, factor); });
    if (!fresh) {
      std::fprintf(stderr, "view frame: %s\n", fresh.message().c_str());
      return 1;
    }
    auto frame = std::make_shared<polar::web::ViewFrame>();
    const double reused = median_ms(repeats, [&] { (void)polar::web::fill_view_frame(header, planes, factor, *frame); });
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    std::printf("%-10s %-6d %-10s %10.2f %7.1f%%\n", size.c_str(), factor, "frame,new", make, make * fps / 10);
    std::printf("%-10s %-6d %-10s %10.2f %7.1f%%   (fresh/reused %.2f)\n", size.c_str(), factor, "frame", reused,
                reused * fps / 10, make / reused);
    double total = reused;
    for (polar::views::View view : polar::views::kAllViews) {
      std::size_t bytes = 0;
      const double ms = median_ms(repeats, [&] {
        auto jpeg = polar::views::encode_view_jpeg(frame->planes, view, quality);
        bytes = jpeg ? jpeg->size() : 0;
      });
      std::printf("%-10s %-6d %-10s %10.2f %7.1f%%   (%zu KiB)\n", size.c_str(), factor, polar::views::view_name(view),
                  ms, ms * fps / 10, bytes / 1024);
      if (view == polar::views::View::Composite)
        total += ms;
    }
    std::printf("%-10s %-6d %-10s %10.2f %7.1f%%   (frame + composite: what one view's viewers cost)\n\n",
                size.c_str(), factor, "total", total, total * fps / 10);
  }
  return 0;
}
