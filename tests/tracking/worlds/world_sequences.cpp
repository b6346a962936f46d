#include "world_sequences.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/evaluation/metrics.hpp"
#include "endoservo/evaluation/run.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/sim/simulator.hpp"
#include "endoservo/tracking/image_view.hpp"

namespace endoservo::worlds {

namespace ev = endoservo::evaluation;

namespace {

// Frames between the simulator's steps: the fluoroscope's 30 fps; a variant keeps every n-th.
constexpr double kSimFrameRateHz = 30.0;
// Centre errors that make a frame "wrong" for the confidence figures (issue 8, item 5).
constexpr double kFlagPrecisionErrorPx = 5.0;
constexpr double kFlagRecallErrorPx = 10.0;

// Continuous-coordinate view transform of a square image of side n: rotation by quarter
// turns clockwise, then a left-right mirror.
cv::Point2d viewPoint(cv::Point2d p, int n, int quarter_turns, bool mirror) {
  for (int k = 0; k < quarter_turns; ++k) p = {n - p.y, p.x};
  if (mirror) p.x = n - p.x;
  return p;
}

void viewImage(const cv::Mat& in, cv::Mat& out, int quarter_turns, bool mirror) {
  static const cv::RotateFlags kTurns[] = {cv::ROTATE_90_CLOCKWISE, cv::ROTATE_180,
                                           cv::ROTATE_90_COUNTERCLOCKWISE};
  cv::Mat turned = in;
  if (quarter_turns % 4 != 0) cv::rotate(in, turned, kTurns[quarter_turns % 4 - 1]);
  if (mirror) {
    cv::flip(turned, out, 1);
  } else {
    out = turned.clone();
  }
}

}  // namespace

std::vector<Sequence> loadSharedSequences(const std::filesystem::path& data_dir,
                                          const std::vector<std::string>& names) {
  const std::vector<std::string> all = {"val_fluoro", "val_phantom", "val_clutter",
                                        "otb_crossing", "vot2014_car", "vot2015_ball1"};
  std::vector<Sequence> out;
  for (const std::string& name : names.empty() ? all : names) {
    const bool val = name.rfind("val_", 0) == 0;
    // The other renderer's boxes are 0-based; OTB and VOT ones 1-based (shared/data README).
    const auto folder = ev::openSequenceFolder(
        data_dir / name, val ? ev::BoxOrigin::kZeroBased : ev::BoxOrigin::kOneBased);
    Sequence s;
    s.name = name;
    s.world = val ? "val" : "public";
    s.truth = folder.ground_truth;
    ev::ImageFilesSource frames(folder.frame_files);
    cv::Mat frame;
    while (frames.next(frame)) {
      cv::Mat grey;
      if (frame.channels() == 3) {
        cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
      } else {
        grey = frame.clone();
      }
      s.frames.push_back(grey);
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<SimVariant> standardSimVariants() {
  std::vector<SimVariant> v;
  // The wire from every side: the simulator's view turned and mirrored.
  for (int q = 0; q < 4; ++q) {
    SimVariant s;
    s.name = "sim_side" + std::to_string(q * 90);
    s.rotate_quarter_turns = q;
    s.seed = 11 + q;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_mirror_lower";
    s.mirror = true;
    s.rotation_deg = 180.0;
    s.start_mm = 150.0;
    s.seed = 21;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_no_marker_j";
    s.marker_mm = 0.0;
    s.rotate_quarter_turns = 1;
    s.seed = 22;
    v.push_back(s);
  }
  // Tips without a marker (the J hook and a straight tip drawn like the shaft), from other
  // sides, at low dose and at the bifurcation with the lead wire in view.
  for (int q : {0, 2, 3}) {
    SimVariant s;
    s.name = "sim_no_marker_side" + std::to_string(q * 90);
    s.marker_mm = 0.0;
    s.rotate_quarter_turns = q;
    s.mirror = q == 3;
    s.seed = 31 + q;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_no_marker_straight_low_dose";
    s.marker_mm = 0.0;
    s.bend_deg = 0.0;
    s.noise_scale = 2.0;
    s.rotate_quarter_turns = 2;
    s.seed = 35;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_no_marker_bifurcation";
    s.marker_mm = 0.0;
    s.start_mm = 130.0;
    s.rotation_deg = 180.0;
    s.seed = 36;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_straight_tip";
    s.bend_deg = 0.0;
    s.rotate_quarter_turns = 3;
    s.seed = 23;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_low_dose";
    s.noise_scale = 3.0;
    s.box_mm = 4.0;
    s.rotate_quarter_turns = 2;
    s.seed = 24;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_zoom_1024";
    s.size_px = 1024;
    s.frame_step = 2;
    s.seed = 25;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_clutter_bifurcation";
    s.start_mm = 130.0;
    s.rotation_deg = 180.0;
    s.seed = 26;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_camera";
    s.camera = true;
    s.rotate_quarter_turns = 1;
    s.mirror = true;
    s.seed = 27;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_fast_7fps";
    s.push_mm_s = 25.0;
    s.frame_step = 4;
    s.frames = 40;
    s.start_mm = 20.0;
    s.seed = 28;
    v.push_back(s);
  }
  {
    // Pulsed fluoroscopy at 3.75 fps during a fast push: the marker jumps 2-3 box sizes.
    SimVariant s;
    s.name = "sim_jumps_3fps";
    s.push_mm_s = 60.0;
    s.frame_step = 8;
    s.frames = 24;
    s.start_mm = 10.0;
    s.seed = 41;
    v.push_back(s);
  }
  // Live frames without contrast, as real fluoroscopy between injections (the default of
  // config/sim.yaml): the wire on the bare background, at 30 fps and in 3.75 fps jumps.
  {
    SimVariant s;
    s.name = "sim_no_contrast";
    s.contrast = sim::VesselContrast::kNone;
    s.rotate_quarter_turns = 1;
    s.seed = 42;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_no_contrast_no_marker";
    s.contrast = sim::VesselContrast::kNone;
    s.marker_mm = 0.0;
    s.rotate_quarter_turns = 3;
    s.seed = 43;
    v.push_back(s);
  }
  {
    SimVariant s;
    s.name = "sim_jumps_3fps_no_contrast";
    s.contrast = sim::VesselContrast::kNone;
    s.push_mm_s = 60.0;
    s.frame_step = 8;
    s.frames = 24;
    s.start_mm = 10.0;
    s.seed = 44;
    v.push_back(s);
  }
  return v;
}

Sequence renderSimVariant(const SimVariant& variant) {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("sim.yaml"));
  sim::SimulatorParams params = sim::SimulatorParams::fromConfig(doc);
  params.width_px = variant.size_px;
  params.height_px = variant.size_px;
  params.seed = variant.seed;
  params.render.style = variant.camera ? sim::RenderStyle::kCamera : sim::RenderStyle::kFluoroscopy;
  params.render.noise_sd_grey *= variant.noise_scale;
  if (variant.marker_mm > 0.0) {
    params.render.tip_marker_mm = variant.marker_mm;
  } else {
    // No radiopaque coil: the tip is drawn like the shaft.
    params.render.tip_grey = params.render.wire_grey;
    params.render.tip_width_mm = params.render.wire_width_mm;
  }
  params.wire.tip_bend_deg = variant.bend_deg;
  params.render.tip_box_mm = variant.box_mm;
  if (!variant.clutter) params.render.distractors.clear();
  params.render.contrast = variant.contrast;
  const auto phantom = sim::VesselPhantom::load(
      sim::VesselPhantom::resolvePath(doc.section("sim").get<std::string>("phantom")));
  sim::Simulator simulator(phantom, params);

  Sequence seq;
  seq.name = variant.name;
  seq.world = "sim";
  const double dt_s = 1.0 / kSimFrameRateHz;
  double push_mm = variant.start_mm;
  // Settle the wire at the start position (the J tip turned first, as an operator would).
  simulator.step(dt_s, 0.0, variant.rotation_deg);
  simulator.step(dt_s, push_mm, variant.rotation_deg);
  cv::Mat rendered, grey, view;
  for (int k = 0; static_cast<int>(seq.frames.size()) < variant.frames; ++k) {
    push_mm += variant.push_mm_s * dt_s;
    simulator.step(dt_s, push_mm, variant.rotation_deg);
    if (k % variant.frame_step != 0) continue;
    const sim::RenderTruth truth = simulator.render(rendered);
    if (rendered.channels() == 3) {
      cv::cvtColor(rendered, grey, cv::COLOR_BGR2GRAY);
    } else {
      grey = rendered;
    }
    viewImage(grey, view, variant.rotate_quarter_turns, variant.mirror);
    const cv::Point2d c = viewPoint({truth.tip_px.x(), truth.tip_px.y()}, variant.size_px,
                                    variant.rotate_quarter_turns, variant.mirror);
    const bool swap = variant.rotate_quarter_turns % 2 == 1;
    const double w = swap ? truth.tip_box_px.height : truth.tip_box_px.width;
    const double h = swap ? truth.tip_box_px.width : truth.tip_box_px.height;
    seq.frames.push_back(view.clone());
    seq.truth.push_back(tracking::Box{c.x, c.y, w, h});
  }
  return seq;
}

std::vector<InitShiftScore> initShiftScores(const Sequence& seq,
                                            const tracking::TrackerParams& params) {
  std::vector<InitShiftScore> scores;
  for (const auto& d : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}}) {
    tracking::Box init = seq.truth.at(0);
    init.cx += d.first;
    init.cy += d.second;
    scores.push_back({d.first, d.second, runPass(seq, params, &init).precision_at_5});
  }
  return scores;
}

PassScores runPass(const Sequence& seq, const tracking::TrackerParams& params,
                   const tracking::Box* init) {
  if (seq.frames.empty() || seq.frames.size() != seq.truth.size()) {
    throw std::invalid_argument("worlds::runPass: sequence '" + seq.name +
                                "' has no frames or frames and truth differ in number");
  }
  tracking::AsmsTracker tracker(params);
  tracker.init(tracking::viewOf(seq.frames[0]), init != nullptr ? *init : seq.truth[0]);
  PassScores out;
  out.results.push_back(tracker.lastResult());
  std::vector<double> ms;
  for (size_t i = 1; i < seq.frames.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    out.results.push_back(tracker.update(tracking::viewOf(seq.frames[i])));
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count());
  }
  // Hidden frames are not scored: the tracker must say lost there.
  std::vector<tracking::Box> boxes, truth;
  std::vector<size_t> scored;
  for (size_t i = 0; i < out.results.size(); ++i) {
    if (!seq.visible.empty() && !seq.visible[i]) {
      if (out.results[i].status != tracking::TrackStatus::kLost) ++out.hidden_not_lost;
      continue;
    }
    boxes.push_back(out.results[i].box);
    truth.push_back(seq.truth[i]);
    scored.push_back(i);
  }
  const ev::FrameScores visible_scores = ev::scoreFrames(boxes, truth);
  // Per frame of the sequence (hidden frames: no error).
  ev::FrameScores scores;
  scores.centre_error_px.assign(out.results.size(), 0.0);
  scores.iou.assign(out.results.size(), 1.0);
  for (size_t k = 0; k < scored.size(); ++k) {
    scores.centre_error_px[scored[k]] = visible_scores.centre_error_px[k];
    scores.iou[scored[k]] = visible_scores.iou[k];
  }
  out.precision_at_5 = ev::precisionAt(visible_scores, 5.0);
  out.success_at_0_5 = ev::successAt(visible_scores, 0.5);
  out.centre_error_px = scores.centre_error_px;
  out.median_update_ms = ev::median(ms);
  int flagged_wrong = 0, wrong_flagged = 0;
  for (size_t i = 1; i < out.results.size(); ++i) {
    const bool flagged = out.results[i].status != tracking::TrackStatus::kTracking;
    const double e = scores.centre_error_px[i];
    if (flagged) {
      ++out.flagged;
      if (e > kFlagPrecisionErrorPx) ++flagged_wrong;
    }
    if (e > kFlagRecallErrorPx) {
      ++out.wrong_10px;
      if (flagged) ++wrong_flagged;
    }
  }
  if (out.flagged > 0) out.flag_precision = static_cast<double>(flagged_wrong) / out.flagged;
  if (out.wrong_10px > 0) out.flag_recall = static_cast<double>(wrong_flagged) / out.wrong_10px;
  return out;
}

tracking::TrackerParams paramsWith(const std::vector<std::string>& overrides) {
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("tracker.yaml"));
  for (const std::string& o : overrides) {
    doc.applyOverride(o.rfind("tracker.", 0) == 0 ? o : "tracker." + o);
  }
  return tracking::TrackerParams::fromConfig(doc.section("tracker"));
}

}  // namespace endoservo::worlds
