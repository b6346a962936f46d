#include "endoservo/control/length_calibration.hpp"

#include <cmath>
#include <cstdio>

namespace endoservo::control {

namespace {
std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
}  // namespace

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
  message_ = "calibration: click one end of " + fixed(known_length_mm_, 1) + " mm";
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
    message_ = "calibration: ends " + fixed(d, 1) + " px apart, need >= " + fixed(kMinCalibrationDistancePx, 0) +
               " px; click the other end again";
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
  message_ = "scale " + fixed(c.mm_per_px, 4) + " mm/px (" + fixed(known_length_mm_, 1) + " mm over " + fixed(d, 1) +
             " px)";
  return c;
}

}  // namespace endoservo::control
