#include "camera/ptp_settings.h"

#include <arv.h>
#include <sys/timex.h>

#include "camera/gobject_ptr.h"

namespace polar::camera {
namespace {

bool available(ArvCamera *camera, const char *feature) {
  return arv_camera_is_feature_available(camera, feature, nullptr);
}

const char *first_available(ArvCamera *camera, const char *a, const char *b) {
  return available(camera, a) ? a : available(camera, b) ? b : nullptr;
}

constexpr std::int64_t kTaiMinusUtcSince2017Ns = 37'000'000'000;

} // namespace

Status apply_ptp(ArvCamera *camera, const PtpConfig &ptp) {
  if (!ptp.enable)
    return {};
  const char *name = first_available(camera, "PtpEnable", "GevIEEE1588");
  const std::string setting = std::string("[camera] ptp = ") + (*ptp.enable ? "on" : "off");
  if (!name)
    return *ptp.enable ? Status::error(setting + ": the camera has neither PtpEnable nor GevIEEE1588; accepted: "
                                                 "off or leave")
                       : Status();
  GErrorSlot e;
  arv_camera_set_boolean(camera, name, *ptp.enable ? TRUE : FALSE, e.out());
  return e.status(setting + ": the camera refused " + name);
}

std::optional<PtpReading> read_ptp(ArvCamera *camera) {
  const char *status = first_available(camera, "PtpStatus", "GevIEEE1588Status");
  if (!status)
    return std::nullopt;
  GErrorSlot e;
  if (available(camera, "PtpDataSetLatch")) {
    arv_camera_execute_command(camera, "PtpDataSetLatch", e.out());
    if (e)
      return std::nullopt;
  }
  PtpReading r;
  const char *value = arv_camera_get_string(camera, status, e.out());
  if (e || !value)
    return std::nullopt;
  r.status = value;
  if (const char *enable = first_available(camera, "PtpEnable", "GevIEEE1588")) {
    r.enabled = arv_camera_get_boolean(camera, enable, e.out());
    if (e)
      return std::nullopt;
  } else {
    r.enabled = r.status != "Disabled";
  }
  if (available(camera, "PtpOffsetFromMaster")) {
    const gint64 offset = arv_camera_get_integer(camera, "PtpOffsetFromMaster", e.out());
    if (!e)
      r.offset_from_master_ns = offset;
  }
  return r;
}

std::int64_t ptp_to_realtime_offset_ns(bool tai) {
  if (!tai)
    return 0;
  timex tx{};
  if (::adjtimex(&tx) >= 0 && tx.tai > 0)
    return std::int64_t(tx.tai) * 1'000'000'000;
  return kTaiMinusUtcSince2017Ns;
}

} // namespace polar::camera
