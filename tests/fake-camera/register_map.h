#pragma once
// Register addresses of polar-fake-camera (see polar-fake-camera.xml, which must agree).
//
// ArvGvFakeCamera's C code interprets a fixed set of addresses itself (payload size from
// width/height/pixel format, pacing from the frame period, start/stop, the exposure and
// gain it hands to the fill callback); our GenICam features for those live exactly there.
// Our own state lives in 0x8000.., which the fake camera stores but never looks at.
#include <cstdint>

namespace polar::fake_camera::reg {

// Interpreted by ArvGvFakeCamera (same values as ARV_FAKE_CAMERA_REGISTER_* in arvfakecamera.h).
inline constexpr std::uint32_t kWidth = 0x100;
inline constexpr std::uint32_t kHeight = 0x104;
inline constexpr std::uint32_t kGainCentiDb = 0x110; // ours: hundredths of a dB
inline constexpr std::uint32_t kGainMode = 0x114;
inline constexpr std::uint32_t kSensorHeight = 0x118;
inline constexpr std::uint32_t kSensorWidth = 0x11c;
inline constexpr std::uint32_t kExposureUs = 0x120;
inline constexpr std::uint32_t kAcquisition = 0x124;
inline constexpr std::uint32_t kPixelFormat = 0x128;
inline constexpr std::uint32_t kAcquisitionMode = 0x12c;
inline constexpr std::uint32_t kOffsetX = 0x130;
inline constexpr std::uint32_t kOffsetY = 0x134;
inline constexpr std::uint32_t kFramePeriodUs = 0x138;

// GigE Vision bootstrap registers (standard addresses).
inline constexpr std::uint32_t kCurrentIpAddress = 0x24;
inline constexpr std::uint32_t kDeviceVersion = 0x88;
inline constexpr std::uint32_t kManufacturerInfo = 0xa8;
// SCSP0, "stream channel source port" (GigE Vision 2.0): the UDP port the camera sends its
// stream from. ArvGvFakeCamera does not fill it in; we do, so that receivers can pin the
// stream socket to the camera's address and port as they would with a real camera.
inline constexpr std::uint32_t kStreamChannelSourcePort = 0xd1c;

// Ours, in memory the fake camera stores but ignores.
inline constexpr std::uint32_t kVendorName = 0x8000;       // string, 32 bytes
inline constexpr std::uint32_t kModelName = 0x8020;        // string, 32 bytes
inline constexpr std::uint32_t kFirmwareVersion = 0x8040;  // string, 32 bytes
inline constexpr std::uint32_t kSensorName = 0x8060;       // string, 32 bytes
inline constexpr std::uint32_t kStringLength = 32;
inline constexpr std::uint32_t kReverseX = 0x8100;
inline constexpr std::uint32_t kReverseY = 0x8104;
inline constexpr std::uint32_t kTemperatureMilliC = 0x8108; // signed
inline constexpr std::uint32_t kFrameRateEnable = 0x810c;
inline constexpr std::uint32_t kFrameIndexHigh = 0x8110;   // last frame produced
inline constexpr std::uint32_t kFrameIndexLow = 0x8114;
inline constexpr std::uint32_t kSceneSeedHigh = 0x8118;
inline constexpr std::uint32_t kSceneSeedLow = 0x811c;
inline constexpr std::uint32_t kSceneName = 0x8200; // string, 32 bytes

} // namespace polar::fake_camera::reg
