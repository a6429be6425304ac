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
// ArvGvFakeCamera's trigger registers. It sends a frame when TriggerMode is 0, or when
// TriggerMode is 1, its trigger source 0x304 is 1 ("software") and 0x30c is 1, which it
// clears. Our TriggerSource and TriggerSoftware live in 0x83xx instead: the fake camera
// keeps 0x304 at 1 and writes 0x30c itself when a trigger's frame is due (trigger_scheduler.h).
inline constexpr std::uint32_t kTriggerMode = 0x300;
inline constexpr std::uint32_t kAravisTriggerSource = 0x304;
inline constexpr std::uint32_t kAravisTriggerSoftware = 0x30c;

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

// Triggers (trigger_scheduler.h). TriggerSource: 0..3 Line0..Line3, 4 Software.
// TriggerActivation: 0 RisingEdge, 1 FallingEdge. TriggerDelay in microseconds.
// TriggerSoftware: the command writes 1; the trigger thread takes it and writes 0.
inline constexpr std::uint32_t kTriggerSource = 0x8300;
inline constexpr std::uint32_t kTriggerActivation = 0x8304;
inline constexpr std::uint32_t kTriggerDelayUs = 0x8308;
inline constexpr std::uint32_t kTriggerSoftware = 0x830c;
inline constexpr std::uint32_t kTriggerSourceSoftware = 4;
inline constexpr std::uint32_t kTriggerActivationFalling = 1;

// PTP (ptp_clock.h). PtpEnable/GevIEEE1588: 0 or 1. PtpStatus/GevIEEE1588Status: the
// latched PtpStatus value (IEEE 1588 portState numbers). PtpOffsetFromMaster: latched,
// signed 32-bit ns. PtpDataSetLatch: the command writes 1; the trigger thread latches and
// writes 0.
inline constexpr std::uint32_t kPtpEnable = 0x8400;
inline constexpr std::uint32_t kPtpStatus = 0x8404;
inline constexpr std::uint32_t kPtpOffsetFromMasterNs = 0x8408;
inline constexpr std::uint32_t kPtpDataSetLatch = 0x840c;

} // namespace polar::fake_camera::reg
