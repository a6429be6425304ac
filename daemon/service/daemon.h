#pragma once
// polard for one camera: binds the publish and control sockets, runs the camera
// supervisor and the frame pipeline, answers the control socket, and talks to systemd.
//
// Security (proto/README.md §5): with [security] server_secret_key set, the ZAP
// authenticator starts before either socket binds and lives until both are closed; both
// sockets are CURVE servers, requests are checked against their key's role, and every
// reload re-reads the authorised keys (a bad file refuses the reload) and cuts off the
// subscribers whose key it removed.
//
// Threads: the caller's thread runs run() — signals (SIGTERM/SIGINT stop, SIGHUP reload),
// sd_notify STATUS= and WATCHDOG=1 (only while the pipeline threads check in); the camera
// supervisor, pipeline and control server have their own (see their headers).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <zmq.hpp>

#include "camera/camera_supervisor.h"
#include "config/daemon_config.h"
#include "control/control_server.h"
#include "kernels/kernel_set.h"
#include "pipeline/frame_pipeline.h"
#include "pipeline/frame_recording.h"
#include "publish/frame_publisher.h"
#include "security/zap_authenticator.h"
#include "service/software_trigger.h"
#include "service/systemd_notifier.h"
#include "web/web_server.h"

namespace polar {

class Daemon final : public control::ControlHandler {
public:
  // Validates everything that can fail before the camera is touched: sockets bind, the
  // model loads. Errors name the config key.
  static Result<std::unique_ptr<Daemon>> create(DaemonConfig config, const kernels::KernelSet &kernels);
  ~Daemon() override;

  // Blocks SIGTERM/SIGINT/SIGHUP in the calling thread; call before create() so every
  // thread inherits the mask and run() receives them.
  static void block_signals();
  // Starts the camera and the pipeline, tells systemd READY=1, and loops until SIGTERM or
  // SIGINT; returns the process exit status.
  int run();

  const std::string &publish_endpoint() const;
  const std::string &control_endpoint() const;
  // "http://HOST:PORT" (or https) as bound; empty without [http].
  std::string web_endpoint() const;

  // ControlHandler (control server thread).
  v1::StatusReply status() override;
  void get_features(const v1::GetFeatureRequest &request, control::Completion<v1::GetFeatureReply> done) override;
  void set_feature(const v1::SetFeatureRequest &request, control::Completion<v1::SetFeatureReply> done) override;
  void reload_config(const v1::ReloadConfigRequest &request,
                     control::Completion<v1::ReloadConfigReply> done) override;
  void snapshot(control::Completion<control::SnapshotFrame> done) override;
  void start_recording(const v1::StartRecordingRequest &request,
                       control::Completion<v1::StartRecordingReply> done) override;
  void stop_recording(const v1::StopRecordingRequest &request,
                      control::Completion<v1::StopRecordingReply> done) override;
  control::ControlError snapshot_expired(std::chrono::milliseconds timeout) override;
  void trigger(const v1::TriggerRequest &request, control::Completion<control::SnapshotFrame> done) override;
  control::ControlError trigger_expired(std::chrono::milliseconds timeout) override;

private:
  explicit Daemon(DaemonConfig config);
  std::string status_line() const;
  v1::ConfigSummary config_summary(const DaemonConfig &config) const;
  v1::ReloadConfigReply reload(bool dry_run, std::string &error);
  void fill_security_stats(v1::SecurityStats &stats) const;
  // What the web endpoint reads: status() with the control server's counters, as the
  // status request gets it (the web thread calls it).
  class WebStatus final : public web::WebSource {
  public:
    explicit WebStatus(Daemon &daemon) : daemon_(daemon) {}
    v1::StatusReply status() override;

  private:
    Daemon &daemon_;
  };

  mutable std::mutex config_mutex_;
  DaemonConfig config_;
  const std::chrono::steady_clock::time_point started_;
  zmq::context_t context_{1};
  // After the context, before the sockets: destroyed after both are closed (ZAP must answer
  // every handshake while a CURVE socket is open). Null with CURVE off.
  std::unique_ptr<security::ZapAuthenticator> authenticator_;
  std::string server_public_key_; // the key CURVE runs with (a reload cannot change it)
  security::AuthorizedKeys authorized_keys_; // the table in effect, for what a reload changes (config_mutex_)
  std::unique_ptr<publish::FramePublisher> publisher_;
  std::unique_ptr<camera::CameraSupervisor> camera_;
  std::unique_ptr<FramePipeline> pipeline_;
  std::unique_ptr<SoftwareTrigger> trigger_; // uses camera_ and pipeline_; gone before they stop
  std::unique_ptr<FrameRecording> recording_; // on camera_'s frame tap; ends before the camera stops
  std::unique_ptr<control::ControlServer> control_;
  // [http]: created last (its thread reads status at once) and stopped first; destroyed
  // after the pipeline stopped (the pipeline shows it frames: frame_observer()).
  WebStatus web_status_{*this};
  std::unique_ptr<web::WebServer> web_;
  // web_ for status(), which the control and web threads call while create() sets web_.
  std::atomic<web::WebServer *> web_stats_{nullptr};
  SystemdNotifier systemd_;
  std::atomic<std::uint64_t> snapshots_waited_{0}; // counted on the control server thread, read by status
};

} // namespace polar
