#pragma once
// Frames of the phantom and the wire: grey fluoroscopy-like (contrast-filled or faint vessels,
// low contrast, quantum noise, motion blur of the tip at speed, breathing motion as a periodic
// translation and scale, optional distractors such as a surgical clip or a lead wire whose end
// looks like a tip) or a colour camera looking at a silicone phantom. Any image size: the
// phantom's view is fitted into it. The static scene is drawn once at construction, so a frame
// costs a warp (only with breathing), the wire, a small blur and the noise.
#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/phantom.hpp"
#include "endoservo/sim/wire.hpp"

namespace endoservo::sim {

enum class RenderStyle : uint8_t { kFluoroscopy, kCamera };
/// How the live frames show the vessels: filled with contrast, washed out (faint), or not at all
/// (fluoroscopy without contrast: soft tissue is invisible; the vessels are seen on the roadmap
/// only). The roadmap (renderRoadmap) is always contrast-filled.
enum class VesselContrast : uint8_t { kFilled, kFaint, kNone };

struct Distractor {
  enum class Kind : uint8_t { kClip, kLeadWire };
  Kind kind = Kind::kClip;
  Vec2 position_mm = Vec2::Zero();  ///< clip centre, or the lead wire's free end (its "tip")
  double angle_deg = 0.0;           ///< clip axis, or the direction the lead wire runs from its end
  double length_mm = 6.0;
};

struct RenderParams {
  RenderStyle style = RenderStyle::kFluoroscopy;
  VesselContrast contrast = VesselContrast::kNone;
  /// Grey levels of the fluoroscopy style (0 black .. 255 white; radiopaque = dark). Kept
  /// close together on purpose: fluoroscopy is low contrast.
  double background_grey = 170.0;
  double background_variation_grey = 16.0;  ///< amplitude of smooth anatomy-like shading
  double vessel_filled_grey = 125.0;        ///< contrast-filled lumen
  double vessel_faint_grey = 158.0;         ///< lumen after the contrast washed out
  double wire_grey = 85.0;
  double tip_grey = 40.0;                   ///< the radiopaque tip coil
  double wire_width_mm = 0.9;
  double tip_width_mm = 1.3;
  /// Length of the radiopaque marker coil at the distal end of the J tip, mm: the part drawn
  /// dark and thick (the rest of the tip is drawn like the body).
  double tip_marker_mm = 2.5;
  double vessel_edge_mm = 0.5;              ///< edge softness (blur sigma) of the lumen
  double noise_sd_grey = 7.0;               ///< quantum noise sd at mid grey (scales with sqrt)
  /// Exposure time of a frame, s: the tip's motion during it is its blur (a pulsed
  /// fluoroscope exposes 5-20 ms; a camera about as long). Capped at motion_blur_max_px.
  double exposure_s = 0.015;
  double motion_blur_max_px = 25.0;
  double breathing_period_s = 4.0;          ///< a breath every 4 s (15 per minute)
  Vec2 breathing_amplitude_mm = Vec2(0.0, 2.0);  ///< peak translation
  double breathing_scale = 0.01;            ///< peak relative scale change
  std::vector<Distractor> distractors;
  double tip_box_mm = 4.0;                  ///< side of the true tip box, mm (at least the marker)
  double tip_box_min_px = 8.0;              ///< the box is never smaller than this

  static RenderParams fromConfig(const core::ConfigNode& render);
};

/// Where the tip is in a rendered frame (after breathing), for evaluation. The tip as seen is
/// the radiopaque marker at the wire's end: what an operator marks and what an appearance
/// tracker locks on. Its centre is `tip_px`; the wire's very end is `end_px`, half a marker
/// length further on.
struct RenderTruth {
  Vec2 tip_px = Vec2::Zero();    ///< centre of the tip marker
  Vec2 end_px = Vec2::Zero();    ///< the wire's distal end
  double tip_heading_deg = 0.0;  ///< image-plane direction of the tip, 0 = +x, + towards +y
  bool tip_visible = false;      ///< tip_px inside the image
  cv::Rect2d tip_box_px;         ///< square centred on tip_px
};

class Renderer {
 public:
  Renderer(const VesselPhantom& phantom, RenderParams params, int width_px, int height_px,
           uint64_t seed);

  /// Renders the wire at time `time_s` into `out` (reallocated only if its size or type
  /// differs: CV_8UC1 for fluoroscopy, CV_8UC3 BGR for the camera style). `tip_velocity_px_s`
  /// is the tip's image velocity, which blurs it over the exposure.
  RenderTruth render(const WireShape& wire, double time_s, const Vec2& tip_velocity_px_s, cv::Mat& out);

  const ImageMapping& mapping() const { return mapping_; }
  const RenderParams& params() const { return params_; }
  int cvType() const { return params_.style == RenderStyle::kCamera ? CV_8UC3 : CV_8UC1; }
  /// The breathing transform at time t: image px of the still phantom -> px in the frame.
  cv::Matx23d breathing(double time_s) const;
  /// Image point of a plane point at time t.
  Vec2 toFramePx(const Vec2& mm, double time_s) const;
  /// The roadmap: the scene with the vessels contrast-filled (a contrast injection; for the
  /// camera, the dyed lumen), the wire as it lies, noise, breathing at `time_s`; no motion blur.
  RenderTruth renderRoadmap(const WireShape& wire, double time_s, cv::Mat& out);
  /// The still scene (vessels, background, distractors) without wire or noise.
  const cv::Mat& background() const { return background_; }

 private:
  void drawBackground(uint64_t seed, VesselContrast contrast, cv::Mat& out) const;
  RenderTruth renderOn(const cv::Mat& background, const WireShape& wire, double time_s,
                       const Vec2& tip_velocity_px_s, cv::Mat& out);
  void addNoise(cv::Mat& out);

  const VesselPhantom& phantom_;
  RenderParams params_;
  ImageMapping mapping_;
  cv::Mat background_;
  cv::Mat roadmap_background_;  ///< drawn on the first renderRoadmap()
  cv::Mat noise_field_;  ///< CV_8SC1, N(0,1) * kNoiseScale, larger than the image
  std::mt19937_64 rng_;
  uint64_t seed_ = 0;
  int noise_lut_[256];   ///< noise sd per grey level * kNoiseScale fixed point
};

}  // namespace endoservo::sim
