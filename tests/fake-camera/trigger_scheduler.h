#pragma once
// GenICam triggers and the PTP registers of polar-fake-camera, on a thread of their own
// ("polar-fake-trig") that looks at the registers every 0.5 ms in trigger mode (every 1 ms
// otherwise) and wakes at once on a line edge (trigger_line.h).
//
// A trigger (TriggerSoftware, or an edge on --trigger-line) at host time t is accepted when
// TriggerMode is On, acquisition runs, TriggerSource names it (and for a line,
// TriggerActivation matches the edge); otherwise it is rejected, as a camera ignores it. An
// accepted trigger's exposure starts at t + TriggerDelay; once exposure start + ExposureTime
// has passed the thread fires the frame: it writes ArvGvFakeCamera's software trigger
// register 0x30c = 1, which that camera's thread (ticking at 1 kHz in trigger mode) takes,
// acknowledges (0x30c = 0) and answers with one frame, whose fill callback takes the
// exposure start (take_fired) for its timestamp. A trigger while the previous triggered
// frame is scheduled or fired but not yet filled is ignored and counted as an overlap.
// TriggerMode Off or AcquisitionStop drops a frame not yet sent.
//
// PTP: PtpEnable is handed to the PtpClock; PtpStatus and PtpOffsetFromMaster are copied
// from it into their registers on PtpDataSetLatch and, since this thread only sees a
// register write on its next tick while a client reads right after executing the command,
// on every tick too: a client that latches and then reads gets values at most ~1 ms old.
//
// Cross-thread registers: ArvGvFakeCamera's register memory is plain memory that its own
// thread reads and writes (GVCP, its trigger check) and this thread too. Every register
// shared here is one 32-bit aligned word, read and written whole (a 4-byte memcpy, which
// on the targets we build for is a single aligned load or store), so neither side sees a
// torn value. The 0x30c handshake cannot lose or invent a frame: only this thread writes 1,
// and only while no fired frame is outstanding; the camera thread writes 0 (its
// acknowledge) before it calls the fill callback, which clears the outstanding frame
// (release) after that; so by the time this thread (acquire) may write 1 again, the
// acknowledge is ordered before it. The exposure start is stored before 0x30c = 1 (release
// fence) and read in the fill callback after the camera thread saw 0x30c = 1 (acquire
// fence), so a fired frame carries its own exposure start. TriggerSoftware and
// PtpDataSetLatch are read and cleared once a tick: commands within one tick (0.5 ms in
// trigger mode; a GVCP round trip on loopback is shorter) are one command, so a
// TriggerSoftware right after another counts once, not as an overlap (the frames are the
// same either way).
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <thread>

#include "core/status.h"
#include "fake_camera_options.h"
#include "ptp_clock.h"
#include "trigger_line.h"

typedef struct _ArvFakeCamera ArvFakeCamera;

namespace polar::fake_camera {

struct TriggerStats {
  std::uint64_t accepted = 0;   // started a frame
  std::uint64_t rejected = 0;   // wrong TriggerMode, TriggerSource or TriggerActivation, or not acquiring
  std::uint64_t overlapped = 0; // came while the previous triggered frame was not sent yet
};

class TriggerScheduler {
public:
  // Installs the line signals, sets the 1 kHz trigger tick and starts the thread. `camera`
  // and `clock` must outlive stop().
  static Result<std::unique_ptr<TriggerScheduler>> start(ArvFakeCamera *camera, const FakeCameraOptions &options,
                                                         PtpClock &clock);
  ~TriggerScheduler(); // stop()
  TriggerScheduler(const TriggerScheduler &) = delete;
  TriggerScheduler &operator=(const TriggerScheduler &) = delete;

  void stop(); // joins the thread; take_fired() still works after it

  // From the fill callback (camera thread): the host CLOCK_REALTIME exposure start of the
  // triggered frame being filled, nullopt for a free-running frame. `trigger_mode_on`: the
  // TriggerMode register now (a frame fired before TriggerMode went Off goes out as a
  // free-running one, and its 0x30c is cleared here since nobody acknowledges it then).
  std::optional<std::int64_t> take_fired(bool trigger_mode_on);
  TriggerStats stats() const;

private:
  TriggerScheduler(ArvFakeCamera *camera, const FakeCameraOptions &options, PtpClock &clock,
                   std::unique_ptr<TriggerLineSignals> line);
  void run();
  void tick();
  void trigger(bool software, Edge edge, std::int64_t host_ns);
  void fire();
  void cancel_fired();
  void update_ptp(std::int64_t host_ns);
  std::uint32_t read(std::uint32_t address) const;
  void write(std::uint32_t address, std::uint32_t value);

  static constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::min();
  ArvFakeCamera *const camera_;
  const FakeCameraOptions options_;
  PtpClock &clock_;
  const std::unique_ptr<TriggerLineSignals> line_;

  // Thread state.
  struct Scheduled {
    std::int64_t exposure_start_ns;
    std::int64_t fire_ns;
  };
  std::optional<Scheduled> scheduled_;
  bool mode_on_ = false, acquiring_ = false;
  PtpStatus printed_status_ = PtpStatus::Disabled;

  // Shared with the camera thread: the exposure start of the fired, not yet filled frame.
  std::atomic<std::int64_t> fired_{kNone};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> accepted_{0}, rejected_{0}, overlapped_{0};
  std::thread thread_;
};

} // namespace polar::fake_camera
