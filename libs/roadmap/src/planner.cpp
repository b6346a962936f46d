// VesselMap: the roadmap analysed once (vesselness, mask, centreline graph), and routes planned
// on it. Each step is a function of its own file in this folder; here they are composed.
#include "endoservo/roadmap/planner.hpp"

#include <algorithm>
#include <chrono>
#include <string>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "bifurcation_marks.hpp"
#include "branch_side.hpp"
#include "graph_prune.hpp"
#include "junction_centring.hpp"
#include "polyline.hpp"
#include "route_polyline.hpp"
#include "route_smoothing.hpp"
#include "skeleton_graph.hpp"
#include "snap.hpp"
#include "vesselness.hpp"
#include "walls.hpp"

namespace endoservo::roadmap {
namespace {

// The lumen's walls are found on the grey image blurred by this sd (px): noise smoothed, the
// lumen's edges (a few px of blur) kept.
constexpr double kWallBlurPx = 2.5;
// An image smaller than this many analysis px a side holds no vessel tree worth a route.
constexpr int kMinSideAnalysisPx = 16;

void checkImage(const cv::Mat& image, const PlannerParams& params) {
  if (image.empty()) throw InvalidRoadmap("roadmap: the image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    throw InvalidRoadmap("roadmap: image type " + std::to_string(image.type()) +
                         " is neither 8-bit grey nor 8-bit BGR");
  const int min_side = kMinSideAnalysisPx * params.downsample;
  if (image.cols < min_side || image.rows < min_side)
    throw InvalidRoadmap("roadmap: image " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         " is too small (at least " + std::to_string(min_side) + " px a side)");
}

/// CV_32F grey with the vessels dark.
cv::Mat darkVesselGrey(const cv::Mat& image, VesselPolarity polarity) {
  cv::Mat grey8;
  if (image.channels() == 3) cv::cvtColor(image, grey8, cv::COLOR_BGR2GRAY);
  else grey8 = image;
  cv::Mat grey;
  grey8.convertTo(grey, CV_32F);
  if (polarity == VesselPolarity::kBright) grey = 255.0 - grey;
  return grey;
}

/// The graph of the mask's skeleton (mask at the analysis size), cleaned.
CentrelineGraph centrelineGraph(const cv::Mat& mask_small, const PlannerParams& params, const cv::Mat& distance) {
  cv::Mat skel;
  cv::ximgproc::thinning(mask_small, skel, cv::ximgproc::THINNING_ZHANGSUEN);
  internal::Skeleton sk;
  sk.on = skel / 255;
  CentrelineGraph g = internal::traceGraph(sk, params.downsample, distance);
  internal::pruneGraph(g, params.spur_max_px);
  if (g.edges.empty()) throw InvalidRoadmap("roadmap: no vessel centreline found");
  return g;
}

}  // namespace

int CentrelineGraph::junctions() const {
  return static_cast<int>(std::count_if(nodes.begin(), nodes.end(), [](const Node& n) {
    return n.kind == NodeKind::kJunction && !n.edges.empty();
  }));
}
int CentrelineGraph::ends() const {
  return static_cast<int>(std::count_if(nodes.begin(), nodes.end(), [](const Node& n) {
    return n.kind == NodeKind::kEnd && !n.edges.empty();
  }));
}

VesselMap VesselMap::analyse(const cv::Mat& image, const PlannerParams& params) {
  params.validate();
  const auto t0 = std::chrono::steady_clock::now();
  checkImage(image, params);
  VesselMap m;
  m.params_ = params;
  m.size_ = image.size();
  const cv::Mat grey = darkVesselGrey(image, params.polarity);
  cv::GaussianBlur(grey, m.grey_, cv::Size(0, 0), kWallBlurPx);
  m.vesselness_ = internal::normalisedVesselness(grey, params);
  cv::Mat mask_small = internal::vesselMask(m.vesselness_, params);
  if (params.wider_scales)
    internal::bridgeGaps(mask_small, grey,
                         *std::max_element(params.scales_px.begin(), params.scales_px.end()) / params.downsample);
  cv::resize(mask_small, m.mask_, m.size_, 0, 0, cv::INTER_NEAREST);
  cv::distanceTransform(m.mask_, m.distance_, cv::DIST_L2, 5);
  m.graph_ = centrelineGraph(mask_small, params, m.distance_);
  m.analyse_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return m;
}

PointPx VesselMap::nearestCentreline(const PointPx& p, double* distance_px) const {
  const internal::OnEdge o = internal::nearestOn(graph_, p);
  if (distance_px) *distance_px = o.distance;
  return o.p;
}

namespace {
/// The distance image's value at p (px; 0 outside the image).
double distanceAt(const cv::Mat& distance, const PointPx& p) {
  const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
  if (x < 0 || y < 0 || x >= distance.cols || y >= distance.rows) return 0.0;
  return distance.at<float>(y, x);
}

/// Walking back from the route's end while the way back is within the widest radius seen, the
/// widest one: at a rounded vessel end, the radius at the centre of its dome.
double lumenRadiusAtEnd(const std::vector<PointPx>& points, const cv::Mat& distance) {
  double radius_px = 0.0, back_px = 0.0;
  for (size_t i = points.size(); i-- > 0;) {
    if (i + 1 < points.size()) back_px += (points[i + 1] - points[i]).norm();
    if (back_px > radius_px && i + 1 < points.size()) break;
    radius_px = std::max(radius_px, distanceAt(distance, points[i]));
  }
  return radius_px;
}
}  // namespace

PlannedRoute VesselMap::plan(const PointPx& tip_px, const PointPx& target_px,
                             const std::vector<PointPx>& hints_px) const {
  using namespace internal;
  const SnappedStops snapped = snapStops(graph_, mask_, params_, tip_px, target_px, hints_px);
  const SkeletonRoute skeleton = joinLegs(graph_, snapped.tip, snapped.stops);
  const std::vector<PassedJunction> passed = junctionsPassed(graph_, skeleton, params_.side_probe_px);
  // Re-centred between the lumen's walls at full resolution, along the smoothed skeleton path.
  const double step_px = params_.step_px;
  const std::vector<PointPx> path = smoothAlong(resample(skeleton.points, step_px), params_.smoothing_px, step_px);
  const WallScan walls = scanWalls(path, grey_, distance_);
  const Centring centring = recentreAtJunctions(path, walls, skeleton.points, passed, graph_, grey_, step_px);
  const std::vector<PointPx> centred = interpolateCorrections(path, centring);
  const std::vector<PointPx> points = finishRoute(keepAdvancing(path, centred, step_px), params_.smoothing_px, step_px);

  PlannedRoute out;
  out.points_px = points;
  out.tip_px = tip_px;
  out.tip_snap_px = snapped.tip.distance;
  out.target_clicked_px = target_px;
  out.target_px = points.back();
  out.target_snap_px = (target_px - out.target_px).norm();
  out.length_px = polylineLength(points);
  out.bifurcations = markBifurcations(points, passed, graph_);
  out.target_lumen_radius_px = lumenRadiusAtEnd(points, distance_);
  return out;
}

}  // namespace endoservo::roadmap
