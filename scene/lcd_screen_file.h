#pragma once
// The simulated screen's state as a file (the writer side is the acquisition tool's
// simulated display; tests/fake-camera/README.md, "The LCD scene"):
//   DIR/screen.txt:
//     polard-lcd-screen 1
//     version <unsigned integer, larger than every earlier one>
//     image <file name inside DIR: [A-Za-z0-9._-]+, no leading dot>
//     homography <9 numbers, row-major, screen -> sensor>
//   DIR/<image>: grey 8- or 16-bit PNG or TIFF, at most kMaxScreenSide pixels on a side;
//     pixel value p = code / (2^bits - 1).
// Parsing and loading never trust the file: every refusal names the line, field and value.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "core/image.h"
#include "core/status.h"
#include "scene/lcd_homography.h"

namespace polar::scene {

inline constexpr int kMaxScreenSide = 8192;
inline constexpr std::size_t kMaxScreenFileBytes = 4096; // four short lines
inline constexpr std::string_view kScreenFileName = "screen.txt";
inline constexpr std::string_view kShownFileName = "shown.txt";
// Below this Hadamard ratio (Homography::conditioning) a homography counts as singular.
inline constexpr double kMinHomographyConditioning = 1e-14;

struct ScreenFile {
  std::uint64_t version = 0;
  std::string image;
  Homography homography; // screen -> sensor
};

// Parses screen.txt's text. Errors: "line N (field): what is wrong ('value'; accepted ...)".
// The homography must be finite and invertible.
Result<ScreenFile> parse_screen_file(std::string_view text);

// Error unless `name` is a plain file name: 1 to 255 characters of [A-Za-z0-9._-], not
// starting with a dot.
Status check_image_name(std::string_view name);

// What the screen shows: the image as [0, 1] values and where it is.
struct ScreenState {
  std::uint64_t version = 0;
  std::string image_name;
  ImageF image;
  Homography to_sensor; // H
  Homography to_screen; // H^-1
  // The sign of w (Homography::w_at) over the whole screen: a sensor pixel whose preimage
  // has the other sign sees the screen's plane behind the camera, not the screen.
  double front_sign = 1.0;
};

// Decodes DIR/<file.image> (see above) and checks the homography against its size (the
// screen must lie on one side of the horizon: w of one sign at its four corners).
Result<std::shared_ptr<const ScreenState>> load_screen_state(const std::string &dir, const ScreenFile &file);

// The shown.txt text for `version` first rendered in the frame with GigE Vision block id
// `frame_id`:
//   polard-lcd-shown 1
//   version V
//   frame_id F
std::string shown_file_text(std::uint64_t version, std::uint64_t frame_id);

// Writes DIR/shown.txt through DIR/shown.txt.tmp and a rename (readers never see half a file).
Status write_shown_file(const std::string &dir, std::uint64_t version, std::uint64_t frame_id);

} // namespace polar::scene
