#include "camera/camera_log.h"

namespace polar::camera {

LogFn log_or_default(LogFn fn) {
  if (fn)
    return fn;
  return [](LogLevel level, const std::string &message) { polar::log(level, "camera", message); };
}

} // namespace polar::camera
