#pragma once
// The live view of the servo app (ViSP X11 display): the frame with the tracked box, the
// route and its target, and beside it a status panel: the supervisor's state and last reason,
// a force bar with the warning and hard-limit marks, the axes' positions and speeds. As in the
// paper, the operator marks the tip by dragging a box (initialises or re-initialises the
// tracker); a click (no drag) sets the target; the key 'e' (or space) is an e-stop. The key
// 'c' calibrates the image scale: the next two clicks are the ends of a known length
// (live_view.calibration_length_mm), for a camera whose frames carry no pixel spacing.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/live_view.hpp"
#include "endoservo/core/config.hpp"

namespace endoservo::control {

class DisplayUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using DisplayEvents = ViewEvents;

/// Where the panel's parts are drawn, in window pixels (for the screenshot tests).
struct PanelLayout {
  int panel_left = 0;        ///< the panel starts right of the frame
  int width = 0, height = 0; ///< the whole window
  int bar_left = 0, bar_top = 0, bar_width = 0, bar_height = 0;  ///< force bar, 0 N at bar_left
  double bar_full_scale_n = 0;  ///< the force at the bar's right end
  int warning_x = 0;         ///< the warning mark (supervisor force_warning_n)
  int hard_limit_x = 0;      ///< the hard-limit mark (supervisor force_hard_limit_n)
  int text_left = 0;         ///< where the panel's text lines start
  int track_line_y = 0;      ///< the row the track line is drawn at (its first when wrapped)
  int barX(double force_n) const;
};
PanelLayout panelLayout(int frame_width, int frame_height, const supervisor::Limits& limits);

/// Colours of the view (RGB), named for what they show.
namespace view_colour {
constexpr unsigned char kRoute[3] = {0, 255, 255};       ///< cyan
constexpr unsigned char kTarget[3] = {255, 0, 0};        ///< red
constexpr unsigned char kTracked[3] = {0, 255, 0};       ///< green (tracking)
constexpr unsigned char kWarningMark[3] = {255, 255, 0}; ///< yellow
constexpr unsigned char kHardLimitMark[3] = {255, 0, 0}; ///< red
constexpr unsigned char kCalibration[3] = {255, 0, 255}; ///< magenta: the ends of the known length
}  // namespace view_colour

/// The view's settings (config/servo.yaml, section live_view).
struct ViewSettings {
  /// The known length the operator clicks to calibrate the scale, mm; 0: no calibration.
  double calibration_length_mm = 10.0;
  static ViewSettings fromConfig(const core::ConfigNode& section);
};

class ServoDisplay : public LiveView {
 public:
  /// Throws DisplayUnavailable when there is no X display.
  explicit ServoDisplay(std::string title, const ViewSettings& settings = {});
  ~ServoDisplay() override;
  /// Draws a snapshot of the loop (the terminal's view thread); returns what the operator did
  /// since the last call.
  DisplayEvents show(const ViewSnapshot& snapshot) override;
  /// The same on the loop itself, from the loop's own thread (the simulated main job).
  DisplayEvents show(const cv::Mat& frame, const ControlLoop& loop, const servo::Route* route);

 private:
  DisplayEvents takeOperatorInput(const cv::Size& frame_size);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace endoservo::control
