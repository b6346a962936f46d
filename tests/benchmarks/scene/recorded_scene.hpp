#pragma once
// The frames a timing benchmark feeds the terminal: the paper's phantom at 1024x1024, the wire
// tip advancing along the trunk at 3 mm/s (30 fps worth of motion), rendered beforehand so that
// the benchmark measures the terminal and not the renderer; with the roadmap of the same scene
// and the phantom's route to the target. The frames are a recording: the tip does not follow
// the commands, which the benchmarks say where it matters.
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/servo/route.hpp"

namespace endoservo::bench {

struct RecordedScene {
  std::vector<cv::Mat> frames;      ///< grey, in order of the tip's advance
  cv::Rect2d init_box;              ///< the tip's box in frames.front(), px
  servo::Route route;               ///< the phantom's true route to the target
  servo::PointPx target_px;         ///< the route's end
  cv::Mat roadmap;                  ///< the contrast-filled roadmap of the first frame's scene
  double pixel_spacing_mm = 0.0;    ///< of the frames and the roadmap
};

/// Renders `frame_count` frames with the shipped config (sim.yaml's size set to 1024x1024).
RecordedScene renderRecordedScene(int frame_count = 120);

}  // namespace endoservo::bench
