#pragma once
// Feature requests (get/set of allow-listed camera features) from any thread, queued and
// bounded, and executed on the supervisor thread, the only one that talks to the camera.
//
// Callers: get_features()/set_feature() check the names against the allow-list at once
// and queue the rest; `done` is called exactly once, on the supervisor thread or (for
// requests refused at once: unknown name (UnknownFeature), a set of a read-only feature
// (ReadOnly), queue full (Busy), closed (Unavailable)) on the caller's.
// The supervisor thread: serve() runs every queued request against the camera it has
// (null while none is connected: answered Unavailable with not_connected_message()).
#include <chrono>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "camera/aravis_camera.h"
#include "camera/camera_features.h"

namespace polar::camera {

using NamedFeatureValues = std::vector<std::pair<std::string, FeatureValue>>;

using FeatureDone = std::function<void(FeatureResult<FeatureValue>)>;

// What the request queue needs from its supervisor.
struct FeatureRequestHooks {
  // Supervisor thread, only while a camera is connected: writes the value (validating it,
  // restarting the stream for geometry features) and calls done once.
  std::function<void(const FeatureSpec &spec, const FeatureValue &value, const FeatureDone &done)> set;
  // Supervisor thread: why a request served without a camera cannot be done.
  std::function<std::string()> not_connected_message;
  // Any thread, without the queue's lock: a request was queued; wake the supervisor.
  std::function<void()> wake;
};

class FeatureRequests {
public:
  FeatureRequests(std::string serial, int max_pending, FeatureRequestHooks hooks);
  FeatureRequests(const FeatureRequests &) = delete;
  FeatureRequests &operator=(const FeatureRequests &) = delete;

  // Requests are refused (Unavailable) until open() and after close().
  void open();
  void close();

  // Names must be allow-listed (allowed_features()); get is all-or-nothing.
  void get_features(std::vector<std::string> names, std::function<void(FeatureResult<NamedFeatureValues>)> done);
  void set_feature(std::string name, FeatureValue value, FeatureDone done);
  // Blocking forms for callers that may wait (tests, tools); Busy after `timeout`.
  FeatureResult<FeatureValue> get_feature(const std::string &name, std::chrono::milliseconds timeout);
  FeatureResult<FeatureValue> set_feature(const std::string &name, FeatureValue value,
                                          std::chrono::milliseconds timeout);

  // Supervisor thread: runs the queued requests, also those queued meanwhile; true if any ran.
  bool serve(AravisCamera *camera);
  bool pending() const; // any thread

private:
  using Request = std::function<void(AravisCamera *camera)>;
  // The refusal (closed: Unavailable; full: Busy) naming `feature`, or nothing when queued.
  std::optional<FeatureError> enqueue(Request request, const std::string &feature);

  const std::string serial_;
  const int max_pending_;
  const FeatureRequestHooks hooks_;

  mutable std::mutex mutex_;
  bool open_ = false;
  std::deque<Request> queue_;
};

} // namespace polar::camera
