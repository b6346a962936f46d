#pragma once
// --display: the frames with the tracked box (green, red when lost, orange at low confidence)
// and the ground truth (yellow) in a ViSP X11 window.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "endoservo/tracking/types.hpp"

namespace endoservo::track_app {

/// No X display to show frames on (DISPLAY unset, or the X server refused the connection).
class DisplayUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FrameDisplay {
 public:
  /// Checks that an X display can be reached; throws DisplayUnavailable saying why and what to
  /// do. The window itself opens with the first frame.
  explicit FrameDisplay(std::string title);
  ~FrameDisplay();
  FrameDisplay(const FrameDisplay&) = delete;
  FrameDisplay& operator=(const FrameDisplay&) = delete;

  void show(const cv::Mat& frame, const tracking::TrackResult& result,
            const std::optional<tracking::Box>& truth, int frame_index);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace endoservo::track_app
