#pragma once
// Ownership of GLib/GObject handles at the Aravis boundary: a unique_ptr that unrefs a
// GObject, and a GError slot that frees its error and turns it into a Status. Aravis
// reports failures through GError; nothing past this boundary sees a GError.
#include <glib-object.h>
#include <glib.h>

#include <memory>
#include <string>
#include <string_view>

#include "core/status.h"

namespace polar::camera {

struct GObjectUnref {
  void operator()(gpointer object) const {
    if (object)
      g_object_unref(object);
  }
};

// Owns one reference to a GObject (ArvCamera, ArvStream, ArvBuffer, ...).
template <typename T> using GObjectPtr = std::unique_ptr<T, GObjectUnref>;

// Takes ownership of a reference returned with "transfer full".
template <typename T> GObjectPtr<T> adopt_gobject(T *object) { return GObjectPtr<T>(object); }

struct GFreeDeleter {
  void operator()(gpointer p) const { g_free(p); }
};
// Arrays Aravis returns to be released with g_free (e.g. arv_camera_dup_available_*).
template <typename T> using GFreePtr = std::unique_ptr<T, GFreeDeleter>;

// Pass `slot.out()` as the GError** of one Aravis call; the error (if any) is freed with
// the slot or by the next out().
class GErrorSlot {
public:
  GErrorSlot() = default;
  GErrorSlot(const GErrorSlot &) = delete;
  GErrorSlot &operator=(const GErrorSlot &) = delete;
  ~GErrorSlot() { g_clear_error(&error_); }

  GError **out() {
    g_clear_error(&error_);
    return &error_;
  }
  bool failed() const { return error_ != nullptr; }
  explicit operator bool() const { return failed(); }
  const GError *get() const { return error_; }
  std::string message() const { return error_ && error_->message ? error_->message : "unknown Aravis error"; }
  // "<what>: <Aravis message>", or OK when nothing failed.
  Status status(std::string_view what) const {
    if (!error_)
      return {};
    return Status::error(std::string(what) + ": " + message());
  }

private:
  GError *error_ = nullptr;
};

} // namespace polar::camera
