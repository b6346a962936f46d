#include "endoservo/sim/force_model.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {

ForceParams ForceParams::fromConfig(const core::ConfigNode& f) {
  f.checkOnlyKeys({"friction_base_n", "friction_per_mm_n", "friction_per_turning_rad",
                   "sliding_velocity_mm_s", "contact_stiffness_n_mm", "contact_hardening_mm",
                   "noise_sd_n", "range_n"});
  ForceParams p;
  p.friction_base_n = f.getInRange("friction_base_n", 0.0, 5.0);
  p.friction_per_mm_n = f.getInRange("friction_per_mm_n", 0.0, 1.0);
  p.friction_per_turning_rad = f.getInRange("friction_per_turning_rad", 0.0, 10.0);
  p.sliding_velocity_mm_s = f.getInRange("sliding_velocity_mm_s", 1e-3, 100.0);
  p.contact_stiffness_n_mm = f.getInRange("contact_stiffness_n_mm", 1e-3, 100.0);
  p.contact_hardening_mm = f.getInRange("contact_hardening_mm", 1e-3, 1000.0);
  p.noise_sd_n = f.getInRange("noise_sd_n", 0.0, 1.0);
  p.range_n = f.getInRange("range_n", 0.1, 1000.0);
  return p;
}

ForceModel::ForceModel(ForceParams params, uint64_t seed) : params_(params), rng_(seed) {}

ForceSample ForceModel::model(const WireState& w, double v_mm_s) const {
  if (!std::isfinite(v_mm_s)) throw SimError("force model: insertion velocity is not finite");
  ForceSample s;
  const double sliding = (params_.friction_base_n + params_.friction_per_mm_n * w.inserted_mm) *
                         (1.0 + params_.friction_per_turning_rad * w.turning_rad);
  s.friction_n = sliding * std::tanh(v_mm_s / params_.sliding_velocity_mm_s);
  if (w.slack_mm > 0.0)
    s.contact_n = params_.contact_stiffness_n_mm * w.slack_mm *
                  (1.0 + w.slack_mm / params_.contact_hardening_mm);
  s.true_n = s.friction_n + s.contact_n;
  s.measured_n = s.true_n;
  return s;
}

ForceSample ForceModel::sample(const WireState& w, double v_mm_s) {
  ForceSample s = model(w, v_mm_s);
  const double raw = s.true_n + params_.noise_sd_n * noise_(rng_);
  s.overrange = std::abs(raw) > params_.range_n;
  s.measured_n = std::clamp(raw, -params_.range_n, params_.range_n);
  return s;
}

}  // namespace endoservo::sim
