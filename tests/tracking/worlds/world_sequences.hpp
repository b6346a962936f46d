#pragma once
// The worlds the tracker's defaults are chosen on, all at once (issue 8): the public and the
// other renderer's sequences of ENDOSERVO_DATA_DIR, and variations the project's own simulator
// renders (wire entering from every side, marker, J and straight tips, low dose, zoom, clutter,
// camera on a phantom, fast pushes at a low frame rate). Shared by the ablation benchmark
// (tests/benchmarks/tracking) and the tracker's world tests, so both judge the same frames.
//
// Sequences are held decoded in memory (grey, 8 bit): a whole ablation runs each configuration
// over every frame without touching the disk again.
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/sim/renderer.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::worlds {

struct Sequence {
  std::string name;
  std::string world;               ///< "public", "val" (the other renderer) or "sim"
  std::vector<cv::Mat> frames;     ///< CV_8UC1
  std::vector<tracking::Box> truth;  ///< one per frame, 0-based pixel-corner convention
  /// One per frame: the target is in view (empty: always). Hidden frames are not scored; the
  /// tracker must report them lost.
  std::vector<bool> visible;
};

/// The shared/data sequences, grey. `names` empty: all six. Throws evaluation errors (missing
/// folder named) when a folder is absent.
std::vector<Sequence> loadSharedSequences(const std::filesystem::path& data_dir,
                                          const std::vector<std::string>& names = {});

/// One variation of the simulator's fluoroscopy or camera frames.
struct SimVariant {
  std::string name;
  bool camera = false;          ///< camera on the phantom (converted to grey) instead of fluoroscopy
  int size_px = 640;            ///< square frames of this side before the view transform
  int rotate_quarter_turns = 0; ///< 0..3: the wire enters the view from another side
  bool mirror = false;          ///< mirrored left-right after the rotation
  double noise_scale = 1.0;     ///< quantum noise multiplied by this (low dose > 1)
  double marker_mm = 2.5;       ///< radiopaque marker length; 0: no marker (tip like the shaft)
  double bend_deg = 60.0;       ///< J tip bend; 0: a straight tip
  bool clutter = true;          ///< the clip and lead-wire distractors of config/sim.yaml
  /// The lumen in the live frames: these worlds were made with it contrast-filled; real live
  /// fluoroscopy (and config/sim.yaml) shows no contrast, the vessels only on the roadmap.
  sim::VesselContrast contrast = sim::VesselContrast::kFilled;
  double push_mm_s = 20.0;      ///< insertion speed (fast: 1.5-2 px a frame at 640 px)
  double box_mm = 6.0;          ///< side of the true tip box (what an operator marks), mm
  int frame_step = 1;           ///< keep every n-th 30 fps frame (4: 7.5 fps pulsed fluoroscopy)
  double rotation_deg = 0.0;    ///< J tip rotation: 0 takes the upper branch, 180 the lower
  double start_mm = 40.0;       ///< push-pull position of the first frame
  int frames = 90;
  unsigned seed = 1;
};

/// The standard set of simulator variations (every side, tips, dose, zoom, clutter, camera,
/// fast push at 7.5 fps).
std::vector<SimVariant> standardSimVariants();

/// Renders a variant with the project's simulator (config/sim.yaml for everything it does not
/// change); the truth is the simulator's tip box, moved with the view transform.
Sequence renderSimVariant(const SimVariant& variant);

/// Result of one tracker pass over a sequence.
struct PassScores {
  double precision_at_5 = 0.0;
  double success_at_0_5 = 0.0;
  /// Confidence: frames flagged (status not kTracking); of them, the share with centre error
  /// over 5 px (precision); of frames with error over 10 px, the share flagged (recall). -1
  /// when the denominator is empty.
  double flag_precision = -1.0;
  double flag_recall = -1.0;
  int flagged = 0;
  int wrong_10px = 0;
  /// Frames where the target is hidden (Sequence::visible) and the tracker did not say lost.
  int hidden_not_lost = 0;
  double median_update_ms = 0.0;
  std::vector<double> centre_error_px;
  std::vector<tracking::TrackResult> results;
};

/// Tracks `seq` from `init` (default: the first truth box) with `params`.
PassScores runPass(const Sequence& seq, const tracking::TrackerParams& params,
                   const tracking::Box* init = nullptr);

/// P@5 from the first truth box shifted by 1 px each way in x and in y.
struct InitShiftScore {
  double dx_px = 0.0, dy_px = 0.0;
  double precision_at_5 = 0.0;
};
std::vector<InitShiftScore> initShiftScores(const Sequence& seq,
                                            const tracking::TrackerParams& params);

/// The default tracker parameters (config/tracker.yaml) with `overrides` ("key=value", the
/// tracker section's keys) applied, checked as the apps' --set is.
tracking::TrackerParams paramsWith(const std::vector<std::string>& overrides);

}  // namespace endoservo::worlds
