#pragma once
// Route planning from a roadmap image, on the terminal: a contrast-filled fluoroscopy frame
// (vessels dark) or a camera view of a phantom whose lumen is visible (dyed, darker than the
// table). Nothing here knows the simulated world: the planner sees only pixels.
//
//   image --(multi-scale Hessian vesselness, Frangi)--> vesselness
//         --(threshold, largest parts)--> vessel mask
//         --(thinning, junctions, end points, spur pruning)--> centreline graph
//   tip, target, hints --(snap to the graph, Dijkstra)--> path along the centreline
//         --(re-centred between the lumen's walls; at junctions one radius in from the plain
//            wall)--> PlannedRoute
//
// The route starts at the tracked tip's point on the centreline and ends at the operator's
// target snapped to the centreline; every bifurcation on the way is marked with the side of
// the branch to take (what servo::Route's bifurcations carry).
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "endoservo/core/config.hpp"

namespace endoservo::roadmap {

using PointPx = Eigen::Vector2d;  ///< image pixels, x right, y down, pixel (i, j) covers [i, i+1)

/// Root of this library's errors.
class RoadmapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The roadmap image is unusable (empty, wrong type, no vessel found).
class InvalidRoadmap : public RoadmapError {
 public:
  using RoadmapError::RoadmapError;
};

/// A route cannot be planned; `why` says which of the reasons, `point_px` the point concerned
/// and `distance_px` how far it was from the nearest centreline.
class PlanError : public RoadmapError {
 public:
  enum class Why : uint8_t {
    kTargetNotInVessel,   ///< the target is farther than snap_max_px from every centreline
    kTipNotInVessel,      ///< the tracked tip is farther than tip_snap_max_px from every centreline
    kHintNotInVessel,     ///< a waypoint hint is farther than snap_max_px from every centreline
    kNotConnected,        ///< target (or a hint) lies in a vessel part the tip's part does not reach
  };
  PlanError(Why why, const PointPx& point_px, double distance_px, const std::string& what)
      : RoadmapError(what), why_(why), point_px_(point_px), distance_px_(distance_px) {}
  Why why() const { return why_; }
  const PointPx& pointPx() const { return point_px_; }
  double distancePx() const { return distance_px_; }

 private:
  Why why_;
  PointPx point_px_;
  double distance_px_;
};
const char* toString(PlanError::Why w);

/// How vessels look in the roadmap.
enum class VesselPolarity : uint8_t { kDark, kBright };

/// Settings of the planner (section `roadmap` of config/servo.yaml); the in-code values are the
/// shipped ones (tests/config/test_shipped_config holds them equal).
struct PlannerParams {
  VesselPolarity polarity = VesselPolarity::kDark;
  /// The image is analysed at 1/downsample of its size (vessels 20-30 px wide at 1024 px need
  /// no more); the centreline is then re-centred at full resolution.
  int downsample = 2;
  /// Hessian scales (Gaussian sigma, px of the full-size image): about a third of the
  /// narrowest and of the widest vessel's width.
  std::vector<double> scales_px = {3.0, 4.5, 6.0, 8.0, 10.0};
  /// Vessels wider than those scales cover are found with wider scales where the image has
  /// them (an aortic trunk beside 1 mm branches): internal::addWiderVessels.
  bool wider_scales = true;
  double frangi_beta = 0.5;   ///< blob suppression (Frangi's beta)
  double frangi_c_fraction = 0.5;  ///< structure term c as a fraction of the largest Hessian norm
  /// A pixel is vessel when its vesselness is at least this fraction of the image's high
  /// vesselness level (99.5th percentile of the vesselness, robust to a few bright spots).
  double threshold_fraction = 0.15;
  double min_part_area_px = 400.0;  ///< smaller vessel parts are noise (full-size px)
  /// Holes in the vessel mask up to this area (full-size px^2) are filled: the vesselness is
  /// low in the middle of a junction or an aneurysm (blob-like), and a hole would be a loop.
  double max_hole_area_px = 3000.0;
  /// End branches of the skeleton reaching less than this beyond their junction's lumen radius
  /// are pruned (spurs into a bump, an aneurysm dome, a clip).
  double spur_max_px = 60.0;
  double snap_max_px = 25.0;        ///< a target or hint farther from a centreline is not in a vessel
  double tip_snap_max_px = 40.0;    ///< likewise for the tracked tip (it may sit on a wall)
  double step_px = 2.0;             ///< spacing of the route's points
  double smoothing_px = 4.0;        ///< Gaussian smoothing of the path along its arc length
  double side_probe_px = 40.0;      ///< how far into a branch its side is judged

  /// The px sizes above hold for this pixel spacing (mm in the vessels' plane); a roadmap with
  /// another spacing uses them scaled (scaledFor).
  double reference_pixel_spacing_mm = 0.166;

  void validate() const;  ///< throws RoadmapError naming the bad value
  /// These settings for a roadmap of `pixel_spacing_mm` (sizes in px scale inversely).
  PlannerParams scaledFor(double pixel_spacing_mm) const;
  static PlannerParams fromConfig(const core::ConfigNode& section);
};

/// The centreline graph of the vessel tree: nodes are end points and junctions (bifurcations),
/// edges the centreline pieces between them (full-size image px, points ordered from a to b).
struct CentrelineGraph {
  enum class NodeKind : uint8_t { kEnd, kJunction };
  struct Node {
    PointPx p = PointPx::Zero();
    NodeKind kind = NodeKind::kEnd;
    double radius_px = 0.0;  ///< lumen radius there
    std::vector<int> edges;
  };
  struct Edge {
    int a = -1, b = -1;
    std::vector<PointPx> points;  ///< from node a to node b, skeleton pixels
    double length_px = 0.0;
  };
  /// A short dead end pruned from a junction (a wide vessel's bump, an aneurysm's dome, a
  /// blob on the wall): no vessel of the graph, but where the lumen bulges to one side.
  struct Spur {
    PointPx base_px = PointPx::Zero();  ///< the junction it left
    PointPx end_px = PointPx::Zero();   ///< its far end
    double length_px = 0.0;
  };
  std::vector<Node> nodes;
  std::vector<Edge> edges;
  std::vector<Spur> spurs;     ///< the pruned dead ends, in the order pruned
  std::vector<int> component;  ///< per node: the connected vessel part it belongs to
  int junctions() const;
  int ends() const;
};

/// A bifurcation on the planned route: where (arc length along the route, px), its point and
/// to which side of the direction of travel the chosen branch leaves (+1 right, -1 left, with x
/// right / y down; "right" is the tangent turned by +90 degrees), as servo::RouteBifurcation.
struct PlannedBifurcation {
  double at_px = 0.0;
  PointPx where_px = PointPx::Zero();
  int side = 0;
  /// The branches not taken there: each one's centreline from where it parts from the route
  /// (a junction radius away from it) out side_probe_px along it (px), so that a tip that
  /// enters one can be told from one on the route.
  std::vector<std::vector<PointPx>> other_branches_px;
};

struct PlannedRoute {
  std::vector<PointPx> points_px;  ///< tip's centreline point first, snapped target last
  std::vector<PlannedBifurcation> bifurcations;
  PointPx target_clicked_px = PointPx::Zero();
  PointPx target_px = PointPx::Zero();  ///< on the centreline
  double target_snap_px = 0.0;          ///< how far the click was moved
  PointPx tip_px = PointPx::Zero();     ///< the tip as given
  double tip_snap_px = 0.0;
  double length_px = 0.0;
  /// The lumen's radius at the target (px): the widest distance to the vessel's edge within
  /// that radius back along the route from the target, so that at a vessel's rounded end it is
  /// the end's own radius, not the distance from the end of its centreline to the dome.
  double target_lumen_radius_px = 0.0;
};

/// A roadmap analysed once (vesselness, mask, graph); routes are then planned on it cheaply.
class VesselMap {
 public:
  /// `image`: CV_8UC1 grey or CV_8UC3 BGR. Throws InvalidRoadmap (empty, other type, no
  /// vessel found) or RoadmapError (bad params).
  static VesselMap analyse(const cv::Mat& image, const PlannerParams& params);

  /// Shortest route along the centrelines from the tip through the hints (in order) to the
  /// target. Throws PlanError naming why it cannot.
  PlannedRoute plan(const PointPx& tip_px, const PointPx& target_px,
                    const std::vector<PointPx>& hints_px = {}) const;

  /// Nearest centreline point to p and its distance (px); infinite distance on an empty graph.
  PointPx nearestCentreline(const PointPx& p, double* distance_px) const;

  const CentrelineGraph& graph() const { return graph_; }
  const cv::Mat& vesselness() const { return vesselness_; }  ///< CV_32F, analysis size, 0..1
  const cv::Mat& mask() const { return mask_; }              ///< CV_8U, full size, 255 = vessel
  const PlannerParams& params() const { return params_; }
  cv::Size size() const { return size_; }
  double analyseMs() const { return analyse_ms_; }

 private:
  struct Impl;
  PlannerParams params_;
  cv::Size size_;
  cv::Mat grey_;        ///< full size, vessels dark, CV_32F smoothed
  cv::Mat vesselness_;
  cv::Mat mask_;
  cv::Mat distance_;    ///< distance to the nearest non-vessel pixel, full size, CV_32F
  CentrelineGraph graph_;
  double analyse_ms_ = 0.0;
};

}  // namespace endoservo::roadmap
