#include "service/feature_errors.h"

namespace polar {

control::ControlError to_control_error(const camera::FeatureError &e) {
  v1::ErrorCode code = v1::ERROR_CODE_INTERNAL;
  switch (e.code) {
  case camera::FeatureErrorCode::UnknownFeature: code = v1::ERROR_CODE_UNKNOWN_FEATURE; break;
  case camera::FeatureErrorCode::InvalidValue: code = v1::ERROR_CODE_INVALID_VALUE; break;
  case camera::FeatureErrorCode::Busy: code = v1::ERROR_CODE_BUSY; break;
  case camera::FeatureErrorCode::CameraError: code = v1::ERROR_CODE_UNAVAILABLE; break;
  case camera::FeatureErrorCode::Unavailable: code = v1::ERROR_CODE_UNAVAILABLE; break;
  case camera::FeatureErrorCode::ReadOnly: code = v1::ERROR_CODE_READ_ONLY; break;
  }
  return {code, e.message, e.feature};
}

} // namespace polar
