// The fake camera's screen.txt (scene/lcd_screen_file.h): the file the LCD acquisition tool
// writes and the simulated camera reads before every frame (tests/fake-camera/README.md,
// "The LCD scene"), through parse_screen_file(). Beyond "no crash, no leak, no UB" it checks
// what the camera relies on: an accepted file names a plain image file and a finite,
// invertible homography; every refusal says which line and field are wrong (or, for the
// size cap, how large the file is).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "scene/lcd_screen_file.h"

namespace {

void require(bool condition) {
  if (!condition)
    std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char *>(data), size);
  auto parsed = polar::scene::parse_screen_file(text);
  if (!parsed.ok()) {
    const std::string &m = parsed.message();
    require(m.rfind("line ", 0) == 0 || (size > polar::scene::kMaxScreenFileBytes && m.find("bytes") != std::string::npos));
    return 0;
  }
  require(size <= polar::scene::kMaxScreenFileBytes);
  require(polar::scene::check_image_name(parsed->image).ok());
  for (double v : parsed->homography.m)
    require(std::isfinite(v));
  require(parsed->homography.conditioning() >= polar::scene::kMinHomographyConditioning);
  require(parsed->homography.inverse().has_value());
  return 0;
}
