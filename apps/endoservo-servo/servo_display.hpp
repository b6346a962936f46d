#pragma once
// The live view of the servo app (ViSP X11 display): the frame with the tracked box, the
// route and its target, the force and the supervisor's state. As in the paper, the operator
// marks the tip by dragging a box (initialises or re-initialises the tracker); a click (no
// drag) sets the target.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "endoservo/control/control_loop.hpp"

namespace endoservo::control {

class DisplayUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DisplayEvents {
  std::optional<tracking::Box> box;        ///< a box the operator dragged
  std::optional<servo::PointPx> target;    ///< a point the operator clicked
};

class ServoDisplay {
 public:
  /// Throws DisplayUnavailable when there is no X display.
  explicit ServoDisplay(std::string title);
  ~ServoDisplay();
  /// Draws the frame and the loop's state; returns what the operator did since the last call.
  DisplayEvents show(const cv::Mat& frame, const ControlLoop& loop, const servo::Route* route);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace endoservo::control
