#pragma once
// The live view's calibration of the image scale by a known length: for a camera whose frames
// carry no pixel spacing (a phantom on a bench, a webcam), the operator clicks the two ends of
// something of known length in the image (a ruler on the phantom, the catheter's marker band
// spacing), and the view's mm per pixel is that length over the clicked distance. Pure: the
// display feeds it the clicks and draws what it says; the unit tests drive it without a screen.
#include <optional>
#include <string>

#include "endoservo/servo/route.hpp"

namespace endoservo::control {

/// A clicked distance shorter than this is refused: a click lands within about a pixel, so
/// below 20 px one pixel is more than 5 % of the scale.
constexpr double kMinCalibrationDistancePx = 20.0;

/// A finished calibration.
struct CalibratedSpacing {
  servo::PointPx first_end_px = servo::PointPx::Zero();
  servo::PointPx second_end_px = servo::PointPx::Zero();
  double distance_px = 0.0;     ///< between the two ends, pixels
  double known_length_mm = 0.0; ///< what the operator said lies between them, mm
  double mm_per_px = 0.0;       ///< known_length_mm / distance_px
};

/// The calibration's steps: one explicit state. Clicks on the frame go to the calibration
/// while it is not kOff, and set no target.
enum class CalibrationState {
  kOff,                ///< clicks set targets
  kAwaitingFirstEnd,   ///< the next click is one end of the known length
  kAwaitingSecondEnd,  ///< the next click is the other end
};

class LengthCalibration {
 public:
  /// `known_length_mm`: the length the operator clicks (config live_view.calibration_length_mm);
  /// 0 means none is configured, and begin() then refuses, saying which key to set.
  explicit LengthCalibration(double known_length_mm);

  /// Starts a calibration (the view's 'c' key); false, with message() saying why, when no
  /// known length is configured.
  bool begin();
  /// Abandons a calibration under way (the 'c' key again, or Escape); the last result stays.
  void cancel();
  /// A click on the frame while calibrating. Returns the calibration when this click is the
  /// second end and the two are far enough apart; a second end too close to the first is
  /// refused (message() says so) and the first end is kept, so the operator clicks again.
  std::optional<CalibratedSpacing> click(const servo::PointPx& p);

  CalibrationState state() const { return state_; }
  bool active() const { return state_ != CalibrationState::kOff; }
  /// The first end once clicked (drawn while awaiting the second).
  const std::optional<servo::PointPx>& firstEnd() const { return first_end_; }
  /// The last finished calibration, if any.
  const std::optional<CalibratedSpacing>& result() const { return result_; }
  /// What the view shows: the next step, the last refusal or the result.
  const std::string& message() const { return message_; }
  double knownLengthMm() const { return known_length_mm_; }

 private:
  double known_length_mm_;
  CalibrationState state_ = CalibrationState::kOff;
  std::optional<servo::PointPx> first_end_;
  std::optional<CalibratedSpacing> result_;
  std::string message_;
};

}  // namespace endoservo::control
