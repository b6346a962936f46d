// TrackerParams from the `tracker:` config section, with range checks.
#include <cmath>
#include <string>

#include "endoservo/tracking/asms_tracker.hpp"

namespace endoservo::tracking {

const char* toString(KernelProfile k) {
  switch (k) {
    case KernelProfile::kEpanechnikov: return "epanechnikov";
    case KernelProfile::kUniform: return "uniform";
    case KernelProfile::kBiweight: return "biweight";
  }
  return "unknown";
}

KernelProfile kernelProfileFromString(const std::string& name) {
  if (name == "epanechnikov") return KernelProfile::kEpanechnikov;
  if (name == "uniform") return KernelProfile::kUniform;
  if (name == "biweight") return KernelProfile::kBiweight;
  throw InvalidInput("kernel profile '" + name + "' is not one of epanechnikov, uniform, biweight");
}

const char* toString(ScaleUpdate s) {
  switch (s) {
    case ScaleUpdate::kPaper: return "paper";
    case ScaleUpdate::kMoment: return "moment";
  }
  return "unknown";
}

ScaleUpdate scaleUpdateFromString(const std::string& name) {
  if (name == "paper") return ScaleUpdate::kPaper;
  if (name == "moment") return ScaleUpdate::kMoment;
  throw InvalidInput("scale update '" + name + "' is not one of paper, moment");
}

namespace {
void require(bool ok, const char* name, double value, const char* range) {
  if (!ok || !std::isfinite(value)) {
    throw InvalidInput(std::string("tracker parameter ") + name + " = " + std::to_string(value) +
                       " is out of range " + range);
  }
}
}  // namespace

void TrackerParams::validate() const {
  require(epsilon > 0 && epsilon <= 100, "epsilon", epsilon, "(0, 100]");
  require(max_iter >= 1 && max_iter <= 100, "max_iter", max_iter, "[1, 100]");
  require(theta_s >= 0 && theta_s <= 1, "theta_s", theta_s, "[0, 1]");
  require(theta_c >= 0 && theta_c <= 1, "theta_c", theta_c, "[0, 1]");
  require(c1 >= 0 && c1 <= 1, "c1", c1, "[0, 1]");
  require(beta >= 0 && beta <= 1, "beta", beta, "[0, 1]");
  require(gamma >= 0 && gamma <= 1, "gamma", gamma, "[0, 1]");
  require(bins_per_channel >= 2 && bins_per_channel <= 32, "bins_per_channel", bins_per_channel,
          "[2, 32]");
  require(lost_similarity >= 0 && lost_similarity <= 1, "lost_similarity", lost_similarity,
          "[0, 1]");
  require(low_confidence_similarity >= lost_similarity && low_confidence_similarity <= 1,
          "low_confidence_similarity", low_confidence_similarity, "[lost_similarity, 1]");
  require(min_visible_fraction >= 0 && min_visible_fraction <= 1, "min_visible_fraction",
          min_visible_fraction, "[0, 1]");
  require(background_share >= 0 && background_share <= 1, "background_share", background_share,
          "[0, 1]");
  require(background_share_colour >= 0 && background_share_colour <= 1, "background_share_colour",
          background_share_colour, "[0, 1]");
  require(background_margin > 0 && background_margin <= 4, "background_margin",
          background_margin, "(0, 4]");
  require(background_update_rate >= 0 && background_update_rate <= 1, "background_update_rate",
          background_update_rate, "[0, 1]");
  require(kernel_scale >= 1 && kernel_scale <= 3, "kernel_scale", kernel_scale, "[1, 3]");
  require(min_kernel_semi_axis_px >= 0.5 && min_kernel_semi_axis_px <= 50,
          "min_kernel_semi_axis_px", min_kernel_semi_axis_px, "[0.5, 50]");
  require(min_scale > 0 && min_scale <= 1, "min_scale", min_scale, "(0, 1]");
  require(max_scale >= 1 && max_scale <= 100, "max_scale", max_scale, "[1, 100]");
  require(max_scale_step >= 1 && max_scale_step <= 2, "max_scale_step", max_scale_step,
          "[1, 2]");
  require(min_box_side_px >= 1 && min_box_side_px <= 100, "min_box_side_px", min_box_side_px,
          "[1, 100]");
  require(reacquire_radius > 0 && reacquire_radius <= 20, "reacquire_radius", reacquire_radius,
          "(0, 20]");
  require(reacquire_ratio >= 0 && reacquire_ratio <= 1, "reacquire_ratio", reacquire_ratio,
          "[0, 1]");
  require(reacquire_starts_per_frame >= 1 && reacquire_starts_per_frame <= 100,
          "reacquire_starts_per_frame", reacquire_starts_per_frame, "[1, 100]");
  require(template_weight >= 0 && template_weight <= 10, "template_weight", template_weight,
          "[0, 10]");
  require(template_update_rate >= 0 && template_update_rate <= 1, "template_update_rate",
          template_update_rate, "[0, 1]");
  require(tip_search_length > 0 && tip_search_length <= 10, "tip_search_length",
          tip_search_length, "(0, 10]");
}

TrackerParams TrackerParams::fromConfig(const core::ConfigNode& t) {
  t.checkOnlyKeys({"epsilon", "max_iter", "theta_s", "theta_c", "c1", "beta", "gamma",
                   "bins_per_channel", "kernel", "scale_update", "force_grey",
                   "low_confidence_similarity", "lost_similarity", "min_visible_fraction",
                   "background_weighting", "background_share", "background_share_colour",
                   "background_margin", "background_update_rate", "kernel_scale",
                   "min_kernel_semi_axis_px", "min_scale", "max_scale", "max_scale_step",
                   "min_box_side_px", "template_weight", "template_refine",
                   "template_update_rate", "marker_centring", "tip_search", "tip_search_length",
                   "reacquire", "reacquire_radius", "reacquire_ratio",
                   "reacquire_starts_per_frame"});
  TrackerParams p;
  p.epsilon = t.getInRange("epsilon", 1e-6, 100.0);
  p.max_iter = t.getIntInRange("max_iter", 1, 100);
  p.theta_s = t.getInRange("theta_s", 0.0, 1.0);
  p.theta_c = t.getInRange("theta_c", 0.0, 1.0);
  p.c1 = t.getInRange("c1", 0.0, 1.0);
  p.beta = t.getInRange("beta", 0.0, 1.0);
  p.gamma = t.getInRange("gamma", 0.0, 1.0);
  p.bins_per_channel = t.getIntInRange("bins_per_channel", 2, 32);
  const std::string kernel = t.get<std::string>("kernel");
  try {
    p.kernel = kernelProfileFromString(kernel);
  } catch (const InvalidInput& e) {
    t.fail("kernel", e.what());
  }
  const std::string scale_update = t.get<std::string>("scale_update");
  try {
    p.scale_update = scaleUpdateFromString(scale_update);
  } catch (const InvalidInput& e) {
    t.fail("scale_update", e.what());
  }
  p.force_grey = t.get<bool>("force_grey");
  p.lost_similarity = t.getInRange("lost_similarity", 0.0, 1.0);
  p.low_confidence_similarity = t.getInRange("low_confidence_similarity", 0.0, 1.0);
  if (p.low_confidence_similarity < p.lost_similarity) {
    t.fail("low_confidence_similarity", "must be at least lost_similarity (" +
                                            std::to_string(p.lost_similarity) + ")");
  }
  p.min_visible_fraction = t.getInRange("min_visible_fraction", 0.0, 1.0);
  p.background_weighting = t.get<bool>("background_weighting");
  p.background_share = t.getInRange("background_share", 0.0, 1.0);
  p.background_share_colour = t.getInRange("background_share_colour", 0.0, 1.0);
  p.background_margin = t.getInRange("background_margin", 0.05, 4.0);
  p.background_update_rate = t.getInRange("background_update_rate", 0.0, 1.0);
  p.kernel_scale = t.getInRange("kernel_scale", 1.0, 3.0);
  p.min_kernel_semi_axis_px = t.getInRange("min_kernel_semi_axis_px", 0.5, 50.0);
  p.min_scale = t.getInRange("min_scale", 0.01, 1.0);
  p.max_scale = t.getInRange("max_scale", 1.0, 100.0);
  p.max_scale_step = t.getInRange("max_scale_step", 1.0, 2.0);
  p.min_box_side_px = t.getInRange("min_box_side_px", 1.0, 100.0);
  p.reacquire = t.get<bool>("reacquire");
  p.reacquire_radius = t.getInRange("reacquire_radius", 0.1, 20.0);
  p.template_weight = t.getInRange("template_weight", 0.0, 10.0);
  p.template_refine = t.get<bool>("template_refine");
  p.marker_centring = t.get<bool>("marker_centring");
  p.tip_search = t.get<bool>("tip_search");
  p.tip_search_length = t.getInRange("tip_search_length", 0.1, 10.0);
  p.template_update_rate = t.getInRange("template_update_rate", 0.0, 1.0);
  p.reacquire_ratio = t.getInRange("reacquire_ratio", 0.0, 1.0);
  p.reacquire_starts_per_frame = t.getIntInRange("reacquire_starts_per_frame", 1, 100);
  p.validate();
  return p;
}

}  // namespace endoservo::tracking
