#pragma once
// A synthetic sequence with exact ground truth: a textured target moving along a closed path
// and growing and shrinking, on a noisy, textured background, in grey or colour. Used by the
// main job, the tests and the benchmark, so they run on frames nobody has to download.
//
// The path is a figure of eight around the image centre and the scale a sine, both with a
// period of `period_frames`, so frame i and frame i + period_frames are identical apart from
// the noise: a benchmark can loop over a few pre-rendered frames without a jump.
#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::evaluation {

struct SyntheticParams {
  int width_px = 640;
  int height_px = 480;
  int frame_count = 100;
  int period_frames = 100;   ///< frames per loop of the path and of the scale cycle
  bool colour = false;       ///< BGR frames (camera on a phantom) instead of grey (fluoroscopy)
  double target_width_px = 40.0;   ///< at scale 1
  double target_height_px = 40.0;  ///< at scale 1
  /// Fastest motion of the target centre along its path, in px per frame (the path's size
  /// follows from it and the period, clamped so that the target stays inside the image).
  double max_speed_px_frame = 3.0;
  double scale_amplitude = 0.2;  ///< scale goes 1 - a ... 1 + a
  double noise_sigma = 8.0;      ///< standard deviation of the per-pixel Gaussian noise, grey levels
  uint32_t seed = 1;             ///< background, texture and noise are reproducible from it
};

class SyntheticSequence {
 public:
  /// Throws std::invalid_argument for sizes that cannot hold the target, non-positive counts.
  explicit SyntheticSequence(const SyntheticParams& params);

  const SyntheticParams& params() const { return params_; }
  int frameCount() const { return params_.frame_count; }
  /// The target's box in frame i (integer corners, 0-based pixel-corner convention): exactly the
  /// pixels the target covers.
  tracking::Box truthAt(int frame_index) const;
  /// Renders frame i into `frame` (CV_8UC1, or CV_8UC3 BGR when colour), reusing its buffer.
  void render(int frame_index, cv::Mat& frame) const;

 private:
  SyntheticParams params_;
  cv::Mat background_;  ///< noise-free background, same type as the frames
  cv::Mat texture_;     ///< the target's texture at a fixed resolution
  double path_half_width_px_ = 0.0;
  double path_half_height_px_ = 0.0;
};

/// The frames of a synthetic sequence as a FrameSource (rendered on demand). The sequence must
/// outlive it.
class SyntheticFrames : public FrameSource {
 public:
  explicit SyntheticFrames(const SyntheticSequence& sequence) : sequence_(sequence) {}
  bool next(cv::Mat& frame) override;
  int frameCount() const override { return sequence_.frameCount(); }
  std::string currentName() const override;

 private:
  const SyntheticSequence& sequence_;
  int next_index_ = 0;
};

/// Writes the sequence as a sequence folder: `folder/img/0001.png ...` and
/// `folder/groundtruth.txt` (1-based, as OTB). Throws WriteError.
void writeSequenceFolder(const SyntheticSequence& sequence, const std::filesystem::path& folder);

}  // namespace endoservo::evaluation
