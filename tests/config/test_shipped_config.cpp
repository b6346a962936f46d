// One truth for configuration: a config-backed struct that keeps in-code defaults (for the
// tests that build one field by field) must hold exactly what config/ ships, so no code runs
// on values nobody ships. supervisor::Limits, servo::ServoParams and control::LoopConfig carry
// no defaults at all (their tests load the shipped files). A new field with a default belongs
// in this list. The per-axis structs (axes::AxisConfig, AxisScale, AxisLimits) have no single
// shipped value: their in-code zeros are placeholders that AxisLimits::validate() rejects.
#include <gtest/gtest.h>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/roadmap/motion.hpp"
#include "endoservo/roadmap/planner.hpp"
#include "endoservo/sim/simulator.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "tracker_service.hpp"

namespace endoservo {
namespace {

core::ConfigDocument load(const char* file) { return core::ConfigDocument::load(core::defaultConfigPath(file)); }

#define SAME(field) EXPECT_EQ(shipped.field, defaults.field) << #field " differs from the shipped config"

TEST(ShippedConfig, TrackerDefaultsAreTheShippedValues) {
  const tracking::TrackerParams shipped = tracking::TrackerParams::fromConfig(load("tracker.yaml").section("tracker"));
  const tracking::TrackerParams defaults;
  SAME(epsilon);
  SAME(max_iter);
  SAME(theta_s);
  SAME(theta_c);
  SAME(c1);
  SAME(beta);
  SAME(gamma);
  SAME(bins_per_channel);
  SAME(kernel);
  SAME(scale_update);
  SAME(force_grey);
  SAME(low_confidence_similarity);
  SAME(lost_similarity);
  SAME(min_visible_fraction);
  SAME(background_weighting);
  SAME(background_share);
  SAME(background_margin);
  SAME(background_update_rate);
  SAME(kernel_scale);
  SAME(min_kernel_semi_axis_px);
  SAME(min_scale);
  SAME(max_scale);
  SAME(max_scale_step);
  SAME(min_box_side_px);
  SAME(template_weight);
  SAME(template_refine);
  SAME(template_update_rate);
  SAME(tip_search);
  SAME(tip_search_length);
  SAME(reacquire);
  SAME(reacquire_radius);
  SAME(reacquire_ratio);
  SAME(reacquire_starts_per_frame);
}

TEST(ShippedConfig, SimulatorDefaultsAreTheShippedValues) {
  const sim::SimulatorParams shipped = sim::SimulatorParams::fromConfig(load("sim.yaml"));
  const sim::SimulatorParams defaults;
  SAME(width_px);
  SAME(height_px);
  SAME(seed);
  SAME(wire.tip_length_mm);
  SAME(wire.tip_bend_deg);
  SAME(wire.diameter_mm);
  SAME(wire.straight_cos_max);
  SAME(wire.side_entry_cos_min);
  SAME(wire.outer_wall_curvature_rad_mm);
  SAME(wire.wobble_fraction);
  SAME(wire.wobble_wavelength_mm);
  SAME(wire.initial_inserted_mm);
  SAME(force.friction_base_n);
  SAME(force.friction_per_mm_n);
  SAME(force.friction_per_turning_rad);
  SAME(force.sliding_velocity_mm_s);
  SAME(force.contact_stiffness_n_mm);
  SAME(force.contact_hardening_mm);
  SAME(force.noise_sd_n);
  SAME(force.range_n);
  SAME(render.style);
  SAME(render.contrast);
  SAME(render.background_grey);
  SAME(render.background_variation_grey);
  SAME(render.vessel_filled_grey);
  SAME(render.vessel_faint_grey);
  SAME(render.wire_grey);
  SAME(render.tip_grey);
  SAME(render.wire_width_mm);
  SAME(render.tip_width_mm);
  SAME(render.tip_marker_mm);
  SAME(render.vessel_edge_mm);
  SAME(render.noise_sd_grey);
  SAME(render.exposure_s);
  SAME(render.motion_blur_max_px);
  SAME(render.breathing_period_s);
  SAME(render.breathing_amplitude_mm);
  SAME(render.breathing_scale);
  SAME(render.tip_box_mm);
  SAME(render.tip_box_min_px);
}

TEST(ShippedConfig, AxesDefaultsAreTheShippedValues) {
  const axes::AxesConfig shipped = axes::AxesConfig::fromConfig(load("axes.yaml"));
  const axes::AxesConfig defaults;
  SAME(bus_interface);
  SAME(clamp_node_id);
  SAME(clamp_output_bit);
  SAME(state_timeout_ms);
  SAME(max_command_interval_s);
  SAME(master.terminal_node);
  SAME(master.terminal_heartbeat_period_ms);
  SAME(master.drive_heartbeat_period_ms);
  SAME(master.heartbeat_missed_periods);
  SAME(master.tpdo_event_timer_ms);
  SAME(master.tpdo_missed_periods);
  SAME(master.sdo_timeout_ms);
  SAME(master.boot_timeout_ms);
  SAME(master.send_timeout_ms);
}

TEST(ShippedConfig, TrackerServiceDefaultsAreTheShippedValues) {
  const trackd::ServiceOptions shipped = trackd::ServiceOptions::fromConfig(load("messaging.yaml").section("trackd"));
  const trackd::ServiceOptions defaults;
  SAME(init_frame_history);
  SAME(max_init_box_area_fraction);
}

TEST(ShippedConfig, RoadmapDefaultsAreTheShippedValues) {
  const core::ConfigDocument servo = load("servo.yaml");
  {
    const roadmap::PlannerParams shipped = roadmap::PlannerParams::fromConfig(servo.section("roadmap"));
    const roadmap::PlannerParams defaults;
    SAME(polarity);
    SAME(downsample);
    SAME(scales_px);
    SAME(wider_scales);
    SAME(frangi_beta);
    SAME(frangi_c_fraction);
    SAME(threshold_fraction);
    SAME(min_part_area_px);
    SAME(max_hole_area_px);
    SAME(spur_max_px);
    SAME(snap_max_px);
    SAME(tip_snap_max_px);
    SAME(step_px);
    SAME(smoothing_px);
    SAME(side_probe_px);
    SAME(reference_pixel_spacing_mm);
  }
  const roadmap::MotionParams shipped = roadmap::MotionParams::fromConfig(servo.section("roadmap_motion"));
  const roadmap::MotionParams defaults;
  SAME(enabled);
  SAME(downsample);
  SAME(smoothing_px);
  SAME(mask_dilate_px);
  SAME(max_iterations);
  SAME(epsilon);
  SAME(max_shift_px);
  SAME(max_scale_change);
  SAME(every_frames);
}

#undef SAME

}  // namespace
}  // namespace endoservo
