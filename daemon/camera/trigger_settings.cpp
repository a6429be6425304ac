#include "camera/trigger_settings.h"

#include <arv.h>

#include <algorithm>
#include <string>
#include <vector>

#include "camera/gobject_ptr.h"

namespace polar::camera {
namespace {

bool available(ArvCamera *camera, const char *feature) {
  return arv_camera_is_feature_available(camera, feature, nullptr);
}

std::vector<std::string> entries_of(ArvCamera *camera, const char *feature) {
  std::vector<std::string> out;
  GErrorSlot e;
  guint n = 0;
  GFreePtr<const char *> entries(arv_camera_dup_available_enumerations_as_strings(camera, feature, &n, e.out()));
  for (guint i = 0; entries && i < n; ++i)
    if (entries.get()[i])
      out.emplace_back(entries.get()[i]);
  return out;
}

std::string joined(const std::vector<std::string> &items) {
  std::string out;
  for (const auto &s : items)
    out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "none" : out;
}

// Writes an enumeration entry the camera offers; `setting` ("trigger_source = Line1") names
// the config key and value in the error.
Status set_entry(ArvCamera *camera, const char *feature, const std::string &entry, const std::string &setting) {
  const std::vector<std::string> offered = entries_of(camera, feature);
  if (std::find(offered.begin(), offered.end(), entry) == offered.end())
    return Status::error("[camera] " + setting + ": the camera's " + feature + " has no entry " + entry +
                         "; it offers: " + joined(offered));
  GErrorSlot e;
  arv_camera_set_string(camera, feature, entry.c_str(), e.out());
  return e.status("[camera] " + setting + ": the camera refused " + feature + " = " + entry);
}

} // namespace

std::string trigger_source_of(const TriggerConfig &trigger) {
  switch (trigger.mode) {
  case TriggerMode::Software: return "Software";
  case TriggerMode::Hardware: return trigger.line;
  case TriggerMode::Free: break;
  }
  return "";
}

Status apply_trigger(ArvCamera *camera, const TriggerConfig &trigger) {
  const std::string mode_setting = std::string("trigger = ") + trigger_mode_name(trigger.mode);
  if (!available(camera, "TriggerMode")) {
    if (trigger.mode == TriggerMode::Free)
      return {};
    return Status::error("[camera] " + mode_setting + ": the camera has no TriggerMode feature; accepted: free");
  }
  // FrameStart is the trigger of each frame (SFNC); other selectors (AcquisitionStart, ...)
  // are left as the camera has them.
  if (available(camera, "TriggerSelector"))
    if (Status st = set_entry(camera, "TriggerSelector", "FrameStart", mode_setting); !st)
      return st;
  // Off first: cameras lock TriggerSource and TriggerActivation while the trigger is on.
  if (Status st = set_entry(camera, "TriggerMode", "Off", mode_setting); !st)
    return st;
  if (trigger.mode == TriggerMode::Free)
    return {};

  const std::string source = trigger_source_of(trigger);
  const std::string source_setting =
      trigger.mode == TriggerMode::Hardware ? "trigger_source = " + source : mode_setting;
  if (Status st = set_entry(camera, "TriggerSource", source, source_setting); !st)
    return st;
  if (trigger.mode == TriggerMode::Hardware) {
    const std::string setting = "trigger_activation = " + trigger.activation;
    if (available(camera, "TriggerActivation")) {
      if (Status st = set_entry(camera, "TriggerActivation", trigger.activation, setting); !st)
        return st;
    } else if (trigger.activation != "RisingEdge") {
      return Status::error("[camera] " + setting + ": the camera has no TriggerActivation feature (it triggers on "
                           "rising edges); accepted: RisingEdge");
    }
  }
  if (trigger.delay_given) {
    const char *name = available(camera, "TriggerDelay")      ? "TriggerDelay"
                       : available(camera, "TriggerDelayAbs") ? "TriggerDelayAbs"
                                                              : nullptr;
    const std::string setting = "trigger_delay_us = " + std::to_string(trigger.delay_us);
    if (!name)
      return Status::error("[camera] " + setting + ": the camera has no TriggerDelay feature; leave the key out");
    GErrorSlot e;
    double min = 0, max = 0;
    arv_camera_get_float_bounds(camera, name, &min, &max, e.out());
    if (!e && (trigger.delay_us < min || trigger.delay_us > max))
      return Status::error("[camera] " + setting + ": the camera's " + name + " accepts " + std::to_string(min) +
                           " .. " + std::to_string(max) + " us");
    arv_camera_set_float(camera, name, trigger.delay_us, e.out());
    if (Status st = e.status("[camera] " + setting + ": the camera refused " + name); !st)
      return st;
  }
  return set_entry(camera, "TriggerMode", "On", mode_setting);
}

} // namespace polar::camera
