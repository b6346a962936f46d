#pragma once
// Running the tracker over a sequence the way the OTB benchmark does (one-pass evaluation): the
// first frame initialises it with the given box, which is also that frame's result; every
// later frame gets one update(). Only update() is timed, never decoding or display.
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::evaluation {

/// What one pass over a sequence produced.
struct TrackedRun {
  std::vector<tracking::TrackResult> results;  ///< one per frame; [0] is the initial box
  std::vector<double> update_ms;               ///< duration of each update() (frames 1..n-1)
  cv::Size frame_size;
  std::vector<tracking::Box> boxes() const;
};

/// Where the initial box came from, for messages about it (a file and line, or "--init").
struct BoxSource {
  std::string file;
  int line = 0;
};

/// Called after every frame (index 0 = the initial frame) with the frame and its result, e.g.
/// to display it or to show progress. Not timed.
using FrameObserver =
    std::function<void(int frame_index, const cv::Mat& frame, const tracking::TrackResult& result)>;

/// Tracks `frames` from `initial_box` (0-based pixel-corner convention). Throws InvalidBox
/// (naming `box_source`) if the box is not inside the first frame, MissingInput / UnreadableFrame
/// from the source, tracking::TrackingError from the tracker. `max_frames` < 0: all frames.
TrackedRun trackFrames(FrameSource& frames, const tracking::Box& initial_box,
                       const BoxSource& box_source, const tracking::TrackerParams& params,
                       const FrameObserver& observer = {}, int max_frames = -1);

/// Checks every ground-truth box (read from `file`, one per line) against the frame size: the
/// first must lie inside the image, later ones must overlap it. Throws InvalidBox naming the
/// file and line.
void checkGroundTruthFits(const std::vector<tracking::Box>& truth, const std::string& file,
                          const cv::Size& frame_size);

}  // namespace endoservo::evaluation
