// The planner's settings (section `roadmap` of config/servo.yaml) and the names of plan errors.
#include <algorithm>
#include <cmath>
#include <string>

#include "endoservo/roadmap/planner.hpp"
#include "text.hpp"

namespace endoservo::roadmap {

using internal::num;

const char* toString(PlanError::Why w) {
  switch (w) {
    case PlanError::Why::kTargetNotInVessel: return "target not in a vessel";
    case PlanError::Why::kTipNotInVessel: return "tip not in a vessel";
    case PlanError::Why::kHintNotInVessel: return "waypoint not in a vessel";
    case PlanError::Why::kNotConnected: return "not connected to the tip's vessels";
  }
  return "?";
}

void PlannerParams::validate() const {
  auto bad = [](const std::string& what) { throw RoadmapError("roadmap planner: " + what); };
  if (downsample < 1 || downsample > 8) bad("downsample " + std::to_string(downsample) + " must be 1..8");
  if (scales_px.empty()) bad("no Hessian scales");
  for (double s : scales_px)
    if (!(s >= 0.5 && s <= 50)) bad("Hessian scale " + num(s) + " px must be 0.5..50");
  if (!(frangi_beta > 0 && frangi_beta <= 5)) bad("frangi_beta must be in (0, 5]");
  if (!(frangi_c_fraction > 0 && frangi_c_fraction <= 5)) bad("frangi_c_fraction must be in (0, 5]");
  if (!(threshold_fraction > 0 && threshold_fraction < 1)) bad("threshold_fraction must be in (0, 1)");
  if (!(min_part_area_px >= 0)) bad("min_part_area_px must be >= 0");
  if (!(spur_max_px >= 0)) bad("spur_max_px must be >= 0");
  if (!(max_hole_area_px >= 0)) bad("max_hole_area_px must be >= 0");
  if (!(snap_max_px > 0) || !(tip_snap_max_px > 0)) bad("snap distances must be > 0");
  if (!(step_px >= 0.25 && step_px <= 20)) bad("step_px must be 0.25..20");
  if (!(smoothing_px >= 0 && smoothing_px <= 50)) bad("smoothing_px must be 0..50");
  if (!(side_probe_px > 2)) bad("side_probe_px must be > 2");
}

PlannerParams PlannerParams::scaledFor(double pixel_spacing_mm) const {
  if (!(pixel_spacing_mm > 0) || !std::isfinite(pixel_spacing_mm))
    throw RoadmapError("roadmap planner: pixel spacing " + num(pixel_spacing_mm) + " mm must be > 0");
  const double f = reference_pixel_spacing_mm / pixel_spacing_mm;  // px here per reference px
  PlannerParams p = *this;
  p.downsample = std::clamp(static_cast<int>(std::lround(downsample * f)), 1, 8);
  for (double& s : p.scales_px) s = std::max(0.5, s * f);
  p.min_part_area_px *= f * f;
  p.max_hole_area_px *= f * f;
  p.spur_max_px *= f;
  p.snap_max_px *= f;
  p.tip_snap_max_px *= f;
  p.step_px = std::clamp(step_px * f, 0.25, 20.0);
  p.smoothing_px *= f;
  p.side_probe_px = std::max(2.5, side_probe_px * f);
  p.reference_pixel_spacing_mm = pixel_spacing_mm;
  return p;
}

PlannerParams PlannerParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"vessel_polarity", "downsample", "scales_px", "wider_scales", "frangi_beta", "frangi_c_fraction",
                   "threshold_fraction", "min_part_area_px", "max_hole_area_px", "spur_max_px", "snap_max_px",
                   "tip_snap_max_px", "step_px", "smoothing_px", "side_probe_px", "reference_pixel_spacing_mm"});
  PlannerParams p;
  const std::string pol = s.get<std::string>("vessel_polarity");
  if (pol == "dark") p.polarity = VesselPolarity::kDark;
  else if (pol == "bright") p.polarity = VesselPolarity::kBright;
  else s.fail("vessel_polarity", "must be dark or bright, not '" + pol + "'");
  p.downsample = s.getIntInRange("downsample", 1, 8);
  p.scales_px = s.get<std::vector<double>>("scales_px");
  if (p.scales_px.empty()) s.fail("scales_px", "needs at least one scale");
  for (double v : p.scales_px)
    if (!(v >= 0.5 && v <= 50)) s.fail("scales_px", "scale " + num(v) + " px is outside 0.5..50");
  p.wider_scales = s.get<bool>("wider_scales");
  p.frangi_beta = s.getInRange("frangi_beta", 0.05, 5);
  p.frangi_c_fraction = s.getInRange("frangi_c_fraction", 0.01, 5);
  p.threshold_fraction = s.getInRange("threshold_fraction", 0.01, 0.99);
  p.min_part_area_px = s.getInRange("min_part_area_px", 0, 1e7);
  p.max_hole_area_px = s.getInRange("max_hole_area_px", 0, 1e7);
  p.spur_max_px = s.getInRange("spur_max_px", 0, 1000);
  p.snap_max_px = s.getInRange("snap_max_px", 0.5, 1000);
  p.tip_snap_max_px = s.getInRange("tip_snap_max_px", 0.5, 1000);
  p.step_px = s.getInRange("step_px", 0.25, 20);
  p.smoothing_px = s.getInRange("smoothing_px", 0, 50);
  p.side_probe_px = s.getInRange("side_probe_px", 2.5, 1000);
  p.reference_pixel_spacing_mm = s.getInRange("reference_pixel_spacing_mm", 0.001, 10);
  p.validate();
  return p;
}

}  // namespace endoservo::roadmap
