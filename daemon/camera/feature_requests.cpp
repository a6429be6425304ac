#include "camera/feature_requests.h"

#include <future>
#include <memory>
#include <optional>

namespace polar::camera {
namespace {

FeatureError busy(std::string feature, std::string message) {
  return {FeatureErrorCode::Busy, std::move(feature), std::move(message)};
}

FeatureError unavailable(std::string feature, std::string message) {
  return {FeatureErrorCode::Unavailable, std::move(feature), std::move(message)};
}

FeatureError unknown_feature(const std::string &name) {
  return {FeatureErrorCode::UnknownFeature, name, "unknown feature '" + name + "'; accepted: " + allowed_feature_names()};
}

} // namespace

FeatureRequests::FeatureRequests(std::string serial, int max_pending, FeatureRequestHooks hooks)
    : serial_(std::move(serial)), max_pending_(max_pending), hooks_(std::move(hooks)) {}

void FeatureRequests::open() {
  std::lock_guard lock(mutex_);
  open_ = true;
}

void FeatureRequests::close() {
  std::lock_guard lock(mutex_);
  open_ = false;
}

std::optional<FeatureError> FeatureRequests::enqueue(Request request, const std::string &feature) {
  {
    std::lock_guard lock(mutex_);
    if (!open_)
      return unavailable(feature, "camera '" + serial_ + "': stopped, taking no requests");
    if (int(queue_.size()) >= max_pending_)
      return busy(feature, "camera '" + serial_ + "': too many pending requests (" + std::to_string(max_pending_) +
                               "); try again");
    queue_.push_back(std::move(request));
  }
  hooks_.wake();
  return std::nullopt;
}

bool FeatureRequests::pending() const {
  std::lock_guard lock(mutex_);
  return !queue_.empty();
}

bool FeatureRequests::serve(AravisCamera *camera) {
  bool any = false;
  for (;;) {
    Request request;
    {
      std::lock_guard lock(mutex_);
      if (queue_.empty())
        return any;
      request = std::move(queue_.front());
      queue_.pop_front();
    }
    request(camera);
    any = true;
  }
}

void FeatureRequests::get_features(std::vector<std::string> names,
                                   std::function<void(FeatureResult<NamedFeatureValues>)> done) {
  std::vector<const FeatureSpec *> specs;
  for (const auto &name : names) {
    const FeatureSpec *spec = find_allowed_feature(name);
    if (!spec)
      return done(unknown_feature(name));
    if (spec->type == FeatureType::Command)
      return done(command_read_error(*spec));
    specs.push_back(spec);
  }
  auto shared_done = std::make_shared<std::function<void(FeatureResult<NamedFeatureValues>)>>(std::move(done));
  const auto refused = enqueue([this, specs, shared_done](AravisCamera *camera) {
    if (!camera)
      return (*shared_done)(unavailable("", hooks_.not_connected_message()));
    NamedFeatureValues values;
    for (const FeatureSpec *spec : specs) {
      FeatureResult<FeatureValue> v = camera->get_feature(*spec);
      if (is_error(v))
        return (*shared_done)(error_of(v));
      values.emplace_back(std::string(spec->name), value_of(v));
    }
    (*shared_done)(std::move(values));
  }, "");
  if (refused)
    (*shared_done)(*refused);
}

void FeatureRequests::set_feature(std::string name, FeatureValue value, FeatureDone done) {
  const FeatureSpec *spec = find_allowed_feature(name);
  if (!spec)
    return done(unknown_feature(name));
  if (!spec->writable)
    return done(FeatureError{FeatureErrorCode::ReadOnly, name,
                             name + " is read-only; writable: " + writable_feature_names()});
  auto shared_done = std::make_shared<FeatureDone>(std::move(done));
  const auto refused = enqueue([this, spec, value = std::move(value), shared_done](AravisCamera *camera) {
    if (!camera)
      return (*shared_done)(unavailable(std::string(spec->name), hooks_.not_connected_message()));
    hooks_.set(*spec, value, *shared_done);
  }, name);
  if (refused)
    (*shared_done)(*refused);
}

FeatureResult<FeatureValue> FeatureRequests::get_feature(const std::string &name, std::chrono::milliseconds timeout) {
  auto promise = std::make_shared<std::promise<FeatureResult<FeatureValue>>>();
  auto future = promise->get_future();
  get_features({name}, [promise](FeatureResult<NamedFeatureValues> r) {
    if (is_error(r))
      promise->set_value(error_of(r));
    else
      promise->set_value(value_of(r).front().second);
  });
  if (future.wait_for(timeout) != std::future_status::ready)
    return busy(name, "camera '" + serial_ + "': no answer within the timeout");
  return future.get();
}

FeatureResult<FeatureValue> FeatureRequests::set_feature(const std::string &name, FeatureValue value,
                                                         std::chrono::milliseconds timeout) {
  auto promise = std::make_shared<std::promise<FeatureResult<FeatureValue>>>();
  auto future = promise->get_future();
  set_feature(name, std::move(value), [promise](FeatureResult<FeatureValue> r) { promise->set_value(std::move(r)); });
  if (future.wait_for(timeout) != std::future_status::ready)
    return busy(name, "camera '" + serial_ + "': no answer within the timeout");
  return future.get();
}

} // namespace polar::camera
