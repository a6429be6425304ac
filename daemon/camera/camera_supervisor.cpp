#include "camera/camera_supervisor.h"

#include <future>

#include "camera/camera_runner.h"
#include "camera/worker_host.h"

namespace polar::camera {

CameraSupervisor::CameraSupervisor(CameraConfig config, SupervisorOptions options)
    : serial_(config.serial), log_(log_or_default(options.log)) {
  if (options.isolation == Isolation::Process)
    host_ = std::make_unique<WorkerHost>(std::move(config), std::move(options));
  else
    runner_ = std::make_unique<CameraRunner>(std::move(config), std::move(options));
}

CameraSupervisor::~CameraSupervisor() { stop(); }

void CameraSupervisor::start() { runner_ ? runner_->start() : host_->start(); }
void CameraSupervisor::stop() { runner_ ? runner_->stop() : host_->stop(); }
FrameQueue &CameraSupervisor::queue() { return runner_ ? runner_->queue() : host_->queue(); }
CameraState CameraSupervisor::state() const { return runner_ ? runner_->state() : host_->state(); }
CameraStatus CameraSupervisor::status() const { return runner_ ? runner_->status() : host_->status(); }
pid_t CameraSupervisor::worker_pid() const { return host_ ? host_->worker_pid() : 0; }

void CameraSupervisor::get_features(std::vector<std::string> names,
                                    std::function<void(FeatureResult<NamedFeatureValues>)> done) {
  runner_ ? runner_->get_features(std::move(names), std::move(done))
          : host_->get_features(std::move(names), std::move(done));
}

void CameraSupervisor::set_feature(std::string name, FeatureValue value, FeatureDone done) {
  runner_ ? runner_->set_feature(std::move(name), std::move(value), std::move(done))
          : host_->set_feature(std::move(name), std::move(value), std::move(done));
}

FeatureResult<FeatureValue> CameraSupervisor::get_feature(const std::string &name, std::chrono::milliseconds timeout) {
  if (runner_)
    return runner_->get_feature(name, timeout);
  auto promise = std::make_shared<std::promise<FeatureResult<FeatureValue>>>();
  auto future = promise->get_future();
  host_->get_features({name}, [promise](FeatureResult<NamedFeatureValues> r) {
    if (is_error(r))
      promise->set_value(error_of(r));
    else
      promise->set_value(value_of(r).front().second);
  });
  if (future.wait_for(timeout) != std::future_status::ready)
    return FeatureError{FeatureErrorCode::Busy, name, "camera '" + serial_ + "': no answer within the timeout"};
  return future.get();
}

FeatureResult<FeatureValue> CameraSupervisor::set_feature(const std::string &name, FeatureValue value,
                                                          std::chrono::milliseconds timeout) {
  if (runner_)
    return runner_->set_feature(name, std::move(value), timeout);
  auto promise = std::make_shared<std::promise<FeatureResult<FeatureValue>>>();
  auto future = promise->get_future();
  host_->set_feature(name, std::move(value),
                     [promise](FeatureResult<FeatureValue> r) { promise->set_value(std::move(r)); });
  if (future.wait_for(timeout) != std::future_status::ready)
    return FeatureError{FeatureErrorCode::Busy, name, "camera '" + serial_ + "': no answer within the timeout"};
  return future.get();
}

void CameraSupervisor::reconfigure(CameraConfig config) {
  if (config.serial != serial_) {
    log_(LogLevel::Error, "[camera] serial=" + config.serial + ": a reload cannot change the camera (running for '" +
                              serial_ + "'); keeping '" + serial_ + "' (restart polard for another camera)");
    config.serial = serial_;
  }
  runner_ ? runner_->reconfigure(std::move(config)) : host_->reconfigure(std::move(config));
}

} // namespace polar::camera
