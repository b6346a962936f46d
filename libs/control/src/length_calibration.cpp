#include "endoservo/control/length_calibration.hpp"

#include <cmath>

#include "endoservo/core/log.hpp"

namespace endoservo::control {

LengthCalibration::LengthCalibration(double known_length_mm)
    : known_length_mm_(std::isfinite(known_length_mm) && known_length_mm > 0 ? known_length_mm : 0.0) {}

bool LengthCalibration::begin() {
  if (known_length_mm_ <= 0) {
    state_ = CalibrationState::kOff;
    message_ = "calibration: no known length (set live_view.calibration_length_mm)";
    return false;
  }
  state_ = CalibrationState::kAwaitingFirstEnd;
  first_end_.reset();
  message_ = fmt::format("calibration: click one end of {:.1f} mm", known_length_mm_);
  return true;
}

void LengthCalibration::cancel() {
  if (state_ == CalibrationState::kOff) return;
  state_ = CalibrationState::kOff;
  first_end_.reset();
  message_ = "calibration cancelled";
}

std::optional<CalibratedSpacing> LengthCalibration::click(const servo::PointPx& p) {
  switch (state_) {
    case CalibrationState::kOff:
      return std::nullopt;
    case CalibrationState::kAwaitingFirstEnd:
      first_end_ = p;
      state_ = CalibrationState::kAwaitingSecondEnd;
      message_ = "calibration: click the other end";
      return std::nullopt;
    case CalibrationState::kAwaitingSecondEnd:
      break;
  }
  const double d = (p - *first_end_).norm();
  if (d < kMinCalibrationDistancePx) {
    message_ = fmt::format("calibration: ends {:.1f} px apart, need >= {:.0f} px; click the other end again", d,
                           kMinCalibrationDistancePx);
    return std::nullopt;
  }
  CalibratedSpacing c;
  c.first_end_px = *first_end_;
  c.second_end_px = p;
  c.distance_px = d;
  c.known_length_mm = known_length_mm_;
  c.mm_per_px = known_length_mm_ / d;
  result_ = c;
  state_ = CalibrationState::kOff;
  first_end_.reset();
  message_ = fmt::format("scale {:.4f} mm/px ({:.1f} mm over {:.1f} px)", c.mm_per_px, known_length_mm_, d);
  return c;
}

}  // namespace endoservo::control
