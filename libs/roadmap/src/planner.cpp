#include "endoservo/roadmap/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <sstream>
#include <cstdio>
#include <cstdlib>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

namespace endoservo::roadmap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A bifurcation is marked this much before the corner found: the servo gates its advance
// 12 px before the mark until the J tip points to the branch, and a late mark lets the tip
// reach the parting of the branches still pointing the wrong way (the corner's estimate
// scatters by about +-6 px).
constexpr double kBifurcationEarlyPx = 4.0;

std::string fmt(const PointPx& p) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << "(" << p.x() << ", " << p.y() << ")";
  return os.str();
}

std::string num(double v) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << v;
  return os.str();
}

double bilinear(const cv::Mat& f, double x, double y) {
  // f is CV_32F; (x, y) in pixel-corner coordinates (pixel (i, j) centred at i + 0.5, j + 0.5).
  const double u = std::clamp(x - 0.5, 0.0, f.cols - 1.001), v = std::clamp(y - 0.5, 0.0, f.rows - 1.001);
  const int i = static_cast<int>(u), j = static_cast<int>(v);
  const double a = u - i, b = v - j;
  const float* r0 = f.ptr<float>(j);
  const float* r1 = f.ptr<float>(std::min(j + 1, f.rows - 1));
  const int i1 = std::min(i + 1, f.cols - 1);
  return (1 - b) * ((1 - a) * r0[i] + a * r0[i1]) + b * ((1 - a) * r1[i] + a * r1[i1]);
}

/// Multi-scale Frangi vesselness of bright tubes in `img` (CV_32F), scales in its own px.
cv::Mat frangi(const cv::Mat& img, const std::vector<double>& sigmas, double beta, double c_fraction) {
  cv::Mat best = cv::Mat::zeros(img.size(), CV_32F);
  cv::Mat g, dxx, dyy, dxy;
  for (double s : sigmas) {
    cv::GaussianBlur(img, g, cv::Size(0, 0), s);
    cv::Sobel(g, dxx, CV_32F, 2, 0, 3, 0.25 * s * s);  // [1 -2 1] x [1 2 1]/4, scale-normalised
    cv::Sobel(g, dyy, CV_32F, 0, 2, 3, 0.25 * s * s);
    cv::Sobel(g, dxy, CV_32F, 1, 1, 3, 0.25 * s * s);
    // Structure term c relative to this scale's largest Hessian norm (Frangi's suggestion).
    double max_norm = 0.0;
    cv::Mat l1(img.size(), CV_32F), l2(img.size(), CV_32F);
    for (int y = 0; y < img.rows; ++y) {
      const float* a = dxx.ptr<float>(y);
      const float* d = dyy.ptr<float>(y);
      const float* b = dxy.ptr<float>(y);
      float* o1 = l1.ptr<float>(y);
      float* o2 = l2.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        const double tr = 0.5 * (a[x] + d[x]);
        const double disc = std::sqrt(0.25 * (a[x] - d[x]) * (a[x] - d[x]) + b[x] * b[x]);
        double e1 = tr + disc, e2 = tr - disc;
        if (std::abs(e1) > std::abs(e2)) std::swap(e1, e2);  // |e1| <= |e2|
        o1[x] = static_cast<float>(e1);
        o2[x] = static_cast<float>(e2);
        max_norm = std::max(max_norm, std::hypot(e1, e2));
      }
    }
    const double c = std::max(1e-6, c_fraction * max_norm);
    for (int y = 0; y < img.rows; ++y) {
      const float* e1 = l1.ptr<float>(y);
      const float* e2 = l2.ptr<float>(y);
      float* out = best.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        if (e2[x] >= 0) continue;  // bright tube: strongly negative across it
        const double rb = e1[x] / e2[x];
        const double s2 = double(e1[x]) * e1[x] + double(e2[x]) * e2[x];
        const double v = std::exp(-rb * rb / (2 * beta * beta)) * (1 - std::exp(-s2 / (2 * c * c)));
        out[x] = std::max(out[x], static_cast<float>(v));
      }
    }
  }
  return best;
}

/// 8-neighbour offsets in circular order (for the crossing number).
const int kNx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
const int kNy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

struct Skeleton {
  cv::Mat on;  ///< CV_8U, 1 = skeleton
  bool at(int x, int y) const {
    return x >= 0 && y >= 0 && x < on.cols && y < on.rows && on.at<uint8_t>(y, x) != 0;
  }
  int neighbours(int x, int y) const {
    int n = 0;
    for (int k = 0; k < 8; ++k) n += at(x + kNx[k], y + kNy[k]);
    return n;
  }
  /// Transitions off -> on around the pixel: 1 end, 2 line, >= 3 junction.
  int crossings(int x, int y) const {
    int c = 0;
    for (int k = 0; k < 8; ++k) c += !at(x + kNx[k], y + kNy[k]) && at(x + kNx[(k + 1) % 8], y + kNy[(k + 1) % 8]);
    return c;
  }
};

double polylineLength(const std::vector<PointPx>& p) {
  double l = 0;
  for (size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

std::vector<PointPx> resample(const std::vector<PointPx>& p, double step) {
  if (p.size() < 2) return p;
  std::vector<double> s(p.size(), 0.0);
  for (size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
  const double len = s.back();
  if (len < 1e-9) return {p.front()};
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  std::vector<PointPx> out;
  size_t j = 1;
  for (int k = 0; k <= n; ++k) {
    const double t = len * k / n;
    while (j + 1 < s.size() && s[j] < t) ++j;
    const double f = (t - s[j - 1]) / std::max(1e-12, s[j] - s[j - 1]);
    out.push_back(p[j - 1] + std::clamp(f, 0.0, 1.0) * (p[j] - p[j - 1]));
  }
  return out;
}

/// Gaussian smoothing of an evenly spaced polyline (spacing `step`), ends held.
std::vector<PointPx> smoothAlong(const std::vector<PointPx>& p, double sigma_px, double step,
                                 const std::vector<bool>* hold = nullptr) {
  if (sigma_px <= 0 || p.size() < 3) return p;
  const int r = static_cast<int>(std::ceil(2.5 * sigma_px / step));
  std::vector<PointPx> out(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    if (hold && (*hold)[i]) {
      out[i] = p[i];
      continue;
    }
    // Shrink the window near the ends so that the end points stay where they are.
    const int ri = std::min<int>(r, static_cast<int>(std::min(i, p.size() - 1 - i)));
    PointPx acc = PointPx::Zero();
    double wsum = 0;
    for (int k = -ri; k <= ri; ++k) {
      const double w = std::exp(-0.5 * (k * step) * (k * step) / (sigma_px * sigma_px));
      acc += w * p[static_cast<size_t>(static_cast<int>(i) + k)];
      wsum += w;
    }
    out[i] = acc / wsum;
  }
  return out;
}

}  // namespace

const char* toString(PlanError::Why w) {
  switch (w) {
    case PlanError::Why::kTargetNotInVessel: return "target not in a vessel";
    case PlanError::Why::kTipNotInVessel: return "tip not in a vessel";
    case PlanError::Why::kHintNotInVessel: return "waypoint not in a vessel";
    case PlanError::Why::kNotConnected: return "not connected to the tip's vessels";
  }
  return "?";
}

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
  s.checkOnlyKeys({"vessel_polarity", "downsample", "scales_px", "frangi_beta", "frangi_c_fraction",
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

// ----------------------------------------------------------------------------------------------

struct VesselMap::Impl {
  /// The centreline graph from a one-pixel skeleton (analysis px), points in full-size px.
  static CentrelineGraph trace(const Skeleton& sk, double ds, const cv::Mat& distance_full) {
    CentrelineGraph g;
    const int w = sk.on.cols, h = sk.on.rows;
    cv::Mat node_of(h, w, CV_32S, cv::Scalar(-1));
    std::vector<std::vector<cv::Point>> node_pixels;
    // Node pixels: ends (one crossing) and junctions (three or more); adjacent junction pixels
    // are one junction.
    cv::Mat is_junction = cv::Mat::zeros(h, w, CV_8U);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!sk.at(x, y)) continue;
        const int c = sk.crossings(x, y);
        const int n = sk.neighbours(x, y);
        if (n <= 1 || c == 1) {
          node_of.at<int>(y, x) = static_cast<int>(node_pixels.size());
          node_pixels.push_back({cv::Point(x, y)});
          CentrelineGraph::Node nd;
          nd.kind = CentrelineGraph::NodeKind::kEnd;
          g.nodes.push_back(nd);
        } else if (c >= 3) {
          is_junction.at<uint8_t>(y, x) = 1;
        }
      }
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!is_junction.at<uint8_t>(y, x) || node_of.at<int>(y, x) >= 0) continue;
        const int id = static_cast<int>(node_pixels.size());
        node_pixels.emplace_back();
        CentrelineGraph::Node nd;
        nd.kind = CentrelineGraph::NodeKind::kJunction;
        g.nodes.push_back(nd);
        std::vector<cv::Point> stack{cv::Point(x, y)};
        node_of.at<int>(y, x) = id;
        while (!stack.empty()) {
          const cv::Point p = stack.back();
          stack.pop_back();
          node_pixels[static_cast<size_t>(id)].push_back(p);
          for (int k = 0; k < 8; ++k) {
            const int qx = p.x + kNx[k], qy = p.y + kNy[k];
            if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
            if (is_junction.at<uint8_t>(qy, qx) && node_of.at<int>(qy, qx) < 0) {
              node_of.at<int>(qy, qx) = id;
              stack.emplace_back(qx, qy);
            }
          }
        }
      }
    auto full = [ds](const cv::Point& p) { return PointPx(ds * (p.x + 0.5), ds * (p.y + 0.5)); };
    for (size_t i = 0; i < g.nodes.size(); ++i) {
      PointPx c = PointPx::Zero();
      for (const cv::Point& p : node_pixels[i]) c += full(p);
      g.nodes[i].p = c / static_cast<double>(node_pixels[i].size());
      g.nodes[i].radius_px = bilinear(distance_full, g.nodes[i].p.x(), g.nodes[i].p.y());
    }
    // Edges: walk from every node pixel along line pixels to the next node.
    cv::Mat visited = cv::Mat::zeros(h, w, CV_8U);
    for (size_t a = 0; a < node_pixels.size(); ++a) {
      for (const cv::Point& start : node_pixels[a]) {
        for (int k = 0; k < 8; ++k) {
          cv::Point q(start.x + kNx[k], start.y + kNy[k]);
          if (!sk.at(q.x, q.y) || visited.at<uint8_t>(q.y, q.x)) continue;
          const int nq = node_of.at<int>(q.y, q.x);
          if (nq >= 0) continue;  // node next to node: handled below (junction clusters merge)
          std::vector<cv::Point> path{start, q};
          visited.at<uint8_t>(q.y, q.x) = 1;
          cv::Point prev = start, cur = q;
          int end_node = -1;
          for (int guard = 0; guard < w * h; ++guard) {
            // A node among the neighbours ends the edge (not the start node right away).
            int found = -1;
            for (int m = 0; m < 8 && found < 0; ++m) {
              const int rx = cur.x + kNx[m], ry = cur.y + kNy[m];
              if (!sk.at(rx, ry) || (rx == prev.x && ry == prev.y)) continue;
              const int nr = node_of.at<int>(ry, rx);
              if (nr >= 0 && (nr != static_cast<int>(a) || path.size() > 3)) {
                found = nr;
                path.emplace_back(rx, ry);
              }
            }
            if (found >= 0) {
              end_node = found;
              break;
            }
            // Else the next line pixel, 4-neighbours first (Zhang-Suen leaves some corners).
            cv::Point next(-1, -1);
            for (int pass = 0; pass < 2 && next.x < 0; ++pass)
              for (int m = pass; m < 8; m += 2) {
                const int rx = cur.x + kNx[m], ry = cur.y + kNy[m];
                if (!sk.at(rx, ry) || visited.at<uint8_t>(ry, rx) || node_of.at<int>(ry, rx) >= 0) continue;
                next = cv::Point(rx, ry);
                break;
              }
            if (next.x < 0) break;  // a dead end that was no node (should not happen)
            visited.at<uint8_t>(next.y, next.x) = 1;
            path.push_back(next);
            prev = cur;
            cur = next;
          }
          if (end_node < 0) continue;
          CentrelineGraph::Edge e;
          e.a = static_cast<int>(a);
          e.b = end_node;
          for (const cv::Point& p : path) e.points.push_back(full(p));
          e.points.front() = g.nodes[static_cast<size_t>(e.a)].p;
          e.points.back() = g.nodes[static_cast<size_t>(e.b)].p;
          e.length_px = polylineLength(e.points);
          g.edges.push_back(std::move(e));
        }
      }
    }
    rebuildAdjacency(g);
    return g;
  }

  static void rebuildAdjacency(CentrelineGraph& g) {
    for (auto& n : g.nodes) n.edges.clear();
    for (size_t i = 0; i < g.edges.size(); ++i) {
      g.nodes[static_cast<size_t>(g.edges[i].a)].edges.push_back(static_cast<int>(i));
      if (g.edges[i].b != g.edges[i].a) g.nodes[static_cast<size_t>(g.edges[i].b)].edges.push_back(static_cast<int>(i));
    }
  }

  /// Removes end branches shorter than the limit (and than the junction's lumen radius times
  /// 1.5: a skeleton spur into a wall's bump), merges the pieces of nodes left with two edges,
  /// and joins junctions closer than their radii (one bifurcation seen as two).
  static void prune(CentrelineGraph& g, double spur_max_px) {
    for (bool changed = true; changed;) {
      changed = false;
      // Spurs.
      std::vector<bool> drop(g.edges.size(), false);
      for (size_t i = 0; i < g.edges.size(); ++i) {
        const auto& e = g.edges[i];
        const auto& na = g.nodes[static_cast<size_t>(e.a)];
        const auto& nb = g.nodes[static_cast<size_t>(e.b)];
        const bool a_end = na.edges.size() == 1, b_end = nb.edges.size() == 1;
        if (a_end == b_end) continue;  // a whole piece, or between junctions
        const auto& junction = a_end ? nb : na;
        if (junction.edges.size() < 3) continue;
        const double limit = std::max(spur_max_px, 1.5 * junction.radius_px);
        if (e.length_px < limit) {
          drop[i] = true;
          changed = true;
          break;  // one at a time: the junction may become a pass-through
        }
      }
      // Loops of a node on itself (a hole in the mask) are dropped too.
      for (size_t i = 0; i < g.edges.size(); ++i)
        if (g.edges[i].a == g.edges[i].b) {
          drop[i] = true;
          changed = true;
        }
      if (changed) {
        std::vector<CentrelineGraph::Edge> kept;
        for (size_t i = 0; i < g.edges.size(); ++i)
          if (!drop[i]) kept.push_back(std::move(g.edges[i]));
        g.edges = std::move(kept);
        rebuildAdjacency(g);
      }
      // Merge through nodes of degree 2.
      for (size_t n = 0; n < g.nodes.size(); ++n) {
        auto& nd = g.nodes[n];
        if (nd.edges.size() != 2) continue;
        const int e1 = nd.edges[0], e2 = nd.edges[1];
        if (e1 == e2) continue;
        auto ea = g.edges[static_cast<size_t>(e1)], eb = g.edges[static_cast<size_t>(e2)];
        // Orient ea to end at n and eb to start at n.
        if (ea.b != static_cast<int>(n)) {
          std::reverse(ea.points.begin(), ea.points.end());
          std::swap(ea.a, ea.b);
        }
        if (eb.a != static_cast<int>(n)) {
          std::reverse(eb.points.begin(), eb.points.end());
          std::swap(eb.a, eb.b);
        }
        if (ea.a == static_cast<int>(n) || eb.b == static_cast<int>(n)) continue;
        CentrelineGraph::Edge m;
        m.a = ea.a;
        m.b = eb.b;
        m.points = ea.points;
        m.points.insert(m.points.end(), eb.points.begin() + 1, eb.points.end());
        m.length_px = polylineLength(m.points);
        std::vector<CentrelineGraph::Edge> kept;
        for (size_t i = 0; i < g.edges.size(); ++i)
          if (static_cast<int>(i) != e1 && static_cast<int>(i) != e2) kept.push_back(std::move(g.edges[i]));
        kept.push_back(std::move(m));
        g.edges = std::move(kept);
        nd.kind = CentrelineGraph::NodeKind::kEnd;  // no longer a junction; unused
        rebuildAdjacency(g);
        changed = true;
        break;
      }
      if (changed) continue;
      // Junctions joined by a short edge are one bifurcation (a wide lumen at the junction,
      // an aneurysm at its apex): keep the longer side's node, move it to their middle.
      for (size_t i = 0; i < g.edges.size(); ++i) {
        const auto e = g.edges[i];
        auto& na = g.nodes[static_cast<size_t>(e.a)];
        auto& nb = g.nodes[static_cast<size_t>(e.b)];
        if (na.edges.size() < 3 || nb.edges.size() < 3 || e.a == e.b) continue;
        if (e.length_px >= na.radius_px + nb.radius_px) continue;
        const PointPx mid = e.points[e.points.size() / 2];
        na.p = mid;
        na.radius_px = std::max(na.radius_px, nb.radius_px);
        for (auto& other : g.edges) {
          if (other.a == e.b) {
            other.a = e.a;
            other.points.front() = mid;
          }
          if (other.b == e.b) {
            other.b = e.a;
            other.points.back() = mid;
          }
          if (other.a == e.a) other.points.front() = mid;
          if (other.b == e.a) other.points.back() = mid;
        }
        g.edges.erase(g.edges.begin() + static_cast<long>(i));
        for (auto& other : g.edges) other.length_px = polylineLength(other.points);
        rebuildAdjacency(g);
        changed = true;
        break;
      }
    }
    // Components.
    g.component.assign(g.nodes.size(), -1);
    int comp = 0;
    for (size_t s = 0; s < g.nodes.size(); ++s) {
      if (g.component[s] >= 0 || g.nodes[s].edges.empty()) continue;
      std::vector<int> stack{static_cast<int>(s)};
      g.component[s] = comp;
      while (!stack.empty()) {
        const int n = stack.back();
        stack.pop_back();
        for (int ei : g.nodes[static_cast<size_t>(n)].edges) {
          const auto& e = g.edges[static_cast<size_t>(ei)];
          for (int o : {e.a, e.b})
            if (g.component[static_cast<size_t>(o)] < 0) {
              g.component[static_cast<size_t>(o)] = comp;
              stack.push_back(o);
            }
        }
      }
      ++comp;
    }
    for (auto& n : g.nodes)
      if (n.edges.size() >= 3) n.kind = CentrelineGraph::NodeKind::kJunction;
      else n.kind = CentrelineGraph::NodeKind::kEnd;
  }
};

VesselMap VesselMap::analyse(const cv::Mat& image, const PlannerParams& params) {
  params.validate();
  const auto t0 = std::chrono::steady_clock::now();
  if (image.empty()) throw InvalidRoadmap("roadmap: the image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3)
    throw InvalidRoadmap("roadmap: image type " + std::to_string(image.type()) +
                         " is neither 8-bit grey nor 8-bit BGR");
  const int min_side = 16 * params.downsample;
  if (image.cols < min_side || image.rows < min_side)
    throw InvalidRoadmap("roadmap: image " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         " is too small (at least " + std::to_string(min_side) + " px a side)");
  VesselMap m;
  m.params_ = params;
  m.size_ = image.size();
  cv::Mat grey8;
  if (image.channels() == 3) cv::cvtColor(image, grey8, cv::COLOR_BGR2GRAY);
  else grey8 = image;
  cv::Mat grey;
  grey8.convertTo(grey, CV_32F);
  if (params.polarity == VesselPolarity::kBright) grey = 255.0 - grey;  // vessels dark from here on
  // Walls are found on this: noise smoothed, the lumen's edges (a few px of blur) kept.
  cv::GaussianBlur(grey, m.grey_, cv::Size(0, 0), 2.5);

  // Vesselness at the analysis size, on the inverted image (vessels bright).
  const double ds = params.downsample;
  cv::Mat small;
  cv::resize(grey, small, cv::Size(), 1.0 / ds, 1.0 / ds, cv::INTER_AREA);
  small = 255.0 - small;
  std::vector<double> sigmas;
  for (double s : params.scales_px) sigmas.push_back(std::max(0.5, s / ds));
  cv::Mat v = frangi(small, sigmas, params.frangi_beta, params.frangi_c_fraction);
  // Normalise by a high percentile, so that one bright spot does not set the scale.
  std::vector<float> vals(v.begin<float>(), v.end<float>());
  const size_t k = static_cast<size_t>(0.995 * (vals.size() - 1));
  std::nth_element(vals.begin(), vals.begin() + static_cast<long>(k), vals.end());
  const double high = vals[k];
  if (!(high > 1e-6)) throw InvalidRoadmap("roadmap: no vessel-like structure in the image");
  m.vesselness_ = cv::min(v / high, 1.0);

  cv::Mat mask_small = m.vesselness_ >= params.threshold_fraction;
  // Smooth the mask's outline (noise makes ragged edges, and ragged edges make skeleton spurs).
  const cv::Mat disk = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(3, 3));
  cv::morphologyEx(mask_small, mask_small, cv::MORPH_CLOSE, disk);
  cv::morphologyEx(mask_small, mask_small, cv::MORPH_OPEN, disk);
  // Drop small parts; fill small holes (a hole would make a loop of the centreline).
  {
    cv::Mat labels, stats, cent;
    const int n = cv::connectedComponentsWithStats(mask_small, labels, stats, cent, 8);
    const double min_area = params.min_part_area_px / (ds * ds);
    cv::Mat keep = cv::Mat::zeros(mask_small.size(), CV_8U);
    for (int i = 1; i < n; ++i)
      if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) keep.setTo(255, labels == i);
    mask_small = keep;
    cv::Mat inv = 255 - mask_small;
    const double max_hole = params.max_hole_area_px / (ds * ds);
    const int nh = cv::connectedComponentsWithStats(inv, labels, stats, cent, 4);
    for (int i = 1; i < nh; ++i) {
      const bool touches = stats.at<int>(i, cv::CC_STAT_LEFT) == 0 || stats.at<int>(i, cv::CC_STAT_TOP) == 0 ||
                           stats.at<int>(i, cv::CC_STAT_LEFT) + stats.at<int>(i, cv::CC_STAT_WIDTH) == inv.cols ||
                           stats.at<int>(i, cv::CC_STAT_TOP) + stats.at<int>(i, cv::CC_STAT_HEIGHT) == inv.rows;
      if (!touches && stats.at<int>(i, cv::CC_STAT_AREA) < max_hole) mask_small.setTo(255, labels == i);
    }
  }
  if (cv::countNonZero(mask_small) == 0) throw InvalidRoadmap("roadmap: no vessel found (empty vessel mask)");
  cv::resize(mask_small, m.mask_, m.size_, 0, 0, cv::INTER_NEAREST);
  cv::distanceTransform(m.mask_, m.distance_, cv::DIST_L2, 5);

  cv::Mat skel;
  cv::ximgproc::thinning(mask_small, skel, cv::ximgproc::THINNING_ZHANGSUEN);
  Skeleton sk;
  sk.on = skel / 255;
  m.graph_ = Impl::trace(sk, ds, m.distance_);
  Impl::prune(m.graph_, params.spur_max_px);
  if (m.graph_.edges.empty()) throw InvalidRoadmap("roadmap: no vessel centreline found");
  m.analyse_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return m;
}

namespace {

struct OnEdge {
  int edge = -1;
  size_t index = 0;  ///< nearest point of the edge's polyline
  PointPx p = PointPx::Zero();
  double distance = kInf;
  double s = 0.0;    ///< arc length along the edge from node a
};

OnEdge nearestOn(const CentrelineGraph& g, const PointPx& q) {
  OnEdge best;
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const auto& pts = g.edges[e].points;
    double s = 0.0;
    for (size_t i = 0; i < pts.size(); ++i) {
      if (i > 0) s += (pts[i] - pts[i - 1]).norm();
      const double d = (pts[i] - q).norm();
      if (d < best.distance) {
        best = OnEdge{static_cast<int>(e), i, pts[i], d, s};
      }
    }
  }
  return best;
}

struct Leg {
  std::vector<PointPx> points;
  std::vector<std::pair<size_t, int>> junctions;  ///< (index in points, node id)
};

}  // namespace

PointPx VesselMap::nearestCentreline(const PointPx& p, double* distance_px) const {
  const OnEdge o = nearestOn(graph_, p);
  if (distance_px) *distance_px = o.distance;
  return o.p;
}

PlannedRoute VesselMap::plan(const PointPx& tip_px, const PointPx& target_px,
                             const std::vector<PointPx>& hints_px) const {
  if (!tip_px.allFinite()) throw RoadmapError("roadmap plan: the tip position is not finite");
  if (!target_px.allFinite()) throw RoadmapError("roadmap plan: the target position is not finite");
  const CentrelineGraph& g = graph_;
  auto inMask = [&](const PointPx& p) {
    const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
    return x >= 0 && y >= 0 && x < mask_.cols && y < mask_.rows && mask_.at<uint8_t>(y, x) != 0;
  };
  const OnEdge tip = nearestOn(g, tip_px);
  if (!(tip.distance <= params_.tip_snap_max_px))
    throw PlanError(PlanError::Why::kTipNotInVessel, tip_px, tip.distance,
                    "roadmap plan: the tip " + fmt(tip_px) + " px is not in a vessel of the roadmap: the nearest "
                    "centreline is " + num(tip.distance) + " px away (at most " + num(params_.tip_snap_max_px) + ")");
  std::vector<OnEdge> stops;
  for (size_t i = 0; i < hints_px.size(); ++i) {
    if (!hints_px[i].allFinite()) throw RoadmapError("roadmap plan: waypoint " + std::to_string(i) + " is not finite");
    const OnEdge h = nearestOn(g, hints_px[i]);
    if (!(h.distance <= params_.snap_max_px) && !inMask(hints_px[i]))
      throw PlanError(PlanError::Why::kHintNotInVessel, hints_px[i], h.distance,
                      "roadmap plan: waypoint " + std::to_string(i) + " " + fmt(hints_px[i]) +
                          " px is not in a vessel: the nearest centreline is " + num(h.distance) +
                          " px away (at most " + num(params_.snap_max_px) + ")");
    stops.push_back(h);
  }
  const OnEdge target = nearestOn(g, target_px);
  if (!(target.distance <= params_.snap_max_px) && !inMask(target_px))
    throw PlanError(PlanError::Why::kTargetNotInVessel, target_px, target.distance,
                    "roadmap plan: the target " + fmt(target_px) + " px is not in a vessel: the nearest "
                    "centreline is " + num(target.distance) + " px away (at most " + num(params_.snap_max_px) + ")");
  stops.push_back(target);
  const int tip_comp = g.component[static_cast<size_t>(g.edges[static_cast<size_t>(tip.edge)].a)];
  for (size_t i = 0; i < stops.size(); ++i) {
    const int c = g.component[static_cast<size_t>(g.edges[static_cast<size_t>(stops[i].edge)].a)];
    if (c != tip_comp) {
      const bool is_target = i + 1 == stops.size();
      const PointPx q = is_target ? target_px : hints_px[i];
      throw PlanError(PlanError::Why::kNotConnected, q, stops[i].distance,
                      "roadmap plan: the " + std::string(is_target ? "target " : "waypoint ") + fmt(q) +
                          " px lies in a vessel that is not connected to the one the tip " + fmt(tip_px) +
                          " px is in");
    }
  }

  // Leg by leg: Dijkstra between points on edges.
  auto edgePart = [&](const OnEdge& o, bool towards_a) {
    // Points from o to node a (towards_a) or to node b.
    const auto& pts = g.edges[static_cast<size_t>(o.edge)].points;
    std::vector<PointPx> out;
    if (towards_a) for (size_t i = o.index + 1; i-- > 0;) out.push_back(pts[i]);
    else for (size_t i = o.index; i < pts.size(); ++i) out.push_back(pts[i]);
    return out;
  };
  auto leg = [&](const OnEdge& from, const OnEdge& to) {
    Leg L;
    const auto& ef = g.edges[static_cast<size_t>(from.edge)];
    const auto& et = g.edges[static_cast<size_t>(to.edge)];
    double direct = kInf;
    if (from.edge == to.edge) direct = std::abs(to.s - from.s);
    // Dijkstra over nodes from both ends of `from`'s edge.
    std::vector<double> dist(g.nodes.size(), kInf);
    std::vector<int> via_edge(g.nodes.size(), -1), prev(g.nodes.size(), -1);
    using QE = std::pair<double, int>;
    std::priority_queue<QE, std::vector<QE>, std::greater<QE>> q;
    auto seed = [&](int n, double d) {
      if (d < dist[static_cast<size_t>(n)]) {
        dist[static_cast<size_t>(n)] = d;
        q.push({d, n});
      }
    };
    seed(ef.a, from.s);
    seed(ef.b, ef.length_px - from.s);
    while (!q.empty()) {
      const auto [d, n] = q.top();
      q.pop();
      if (d > dist[static_cast<size_t>(n)]) continue;
      for (int ei : g.nodes[static_cast<size_t>(n)].edges) {
        const auto& e = g.edges[static_cast<size_t>(ei)];
        const int o = e.a == n ? e.b : e.a;
        const double nd = d + e.length_px;
        if (nd < dist[static_cast<size_t>(o)]) {
          dist[static_cast<size_t>(o)] = nd;
          via_edge[static_cast<size_t>(o)] = ei;
          prev[static_cast<size_t>(o)] = n;
          q.push({nd, o});
        }
      }
    }
    const double via_a = dist[static_cast<size_t>(et.a)] + to.s;
    const double via_b = dist[static_cast<size_t>(et.b)] + (et.length_px - to.s);
    if (direct <= std::min(via_a, via_b)) {
      const auto& pts = ef.points;
      if (to.index >= from.index) for (size_t i = from.index; i <= to.index; ++i) L.points.push_back(pts[i]);
      else for (size_t i = from.index + 1; i-- > to.index;) L.points.push_back(pts[i]);
      return L;
    }
    const int end_node = via_a <= via_b ? et.a : et.b;
    std::vector<int> chain{end_node};
    while (prev[static_cast<size_t>(chain.back())] >= 0) chain.push_back(prev[static_cast<size_t>(chain.back())]);
    std::reverse(chain.begin(), chain.end());
    // Start: along `from`'s edge to the first node of the chain.
    L.points = edgePart(from, chain.front() == ef.a);
    L.junctions.push_back({L.points.size() - 1, chain.front()});
    for (size_t i = 1; i < chain.size(); ++i) {
      const auto& e = g.edges[static_cast<size_t>(via_edge[static_cast<size_t>(chain[i])])];
      std::vector<PointPx> pts = e.points;
      if (e.a != chain[i - 1]) std::reverse(pts.begin(), pts.end());
      L.points.insert(L.points.end(), pts.begin() + 1, pts.end());
      L.junctions.push_back({L.points.size() - 1, chain[i]});
    }
    std::vector<PointPx> last = edgePart(to, end_node == et.a);
    std::reverse(last.begin(), last.end());  // node -> to
    L.points.insert(L.points.end(), last.begin() + 1, last.end());
    return L;
  };

  std::vector<PointPx> raw;
  std::vector<std::pair<size_t, int>> nodes_on_path;
  OnEdge from = tip;
  for (const OnEdge& s : stops) {
    Leg L = leg(from, s);
    const size_t base = raw.empty() ? 0 : raw.size() - 1;
    if (!raw.empty()) raw.pop_back();
    for (auto& [i, n] : L.junctions) nodes_on_path.push_back({base + i, n});
    raw.insert(raw.end(), L.points.begin(), L.points.end());
    from = s;
  }
  if (raw.size() < 2) raw = {tip.p, target.p};

  std::vector<double> s_raw(raw.size(), 0.0);
  for (size_t i = 1; i < raw.size(); ++i) s_raw[i] = s_raw[i - 1] + (raw[i] - raw[i - 1]).norm();

  // Bifurcations: at each junction passed, which side the chosen branch leaves on, judged
  // against the other branches of that junction (side_probe_px into each).
  struct Passed {
    size_t raw_index;
    int node;
    int side;
  };
  std::vector<Passed> passed;
  for (const auto& [idx, n] : nodes_on_path) {
    const auto& node = g.nodes[static_cast<size_t>(n)];
    if (node.edges.size() < 3 || idx == 0 || idx + 1 >= raw.size()) continue;
    const PointPx j = node.p;
    const double probe = params_.side_probe_px;
    size_t back = idx, fwd = idx;
    while (back > 0 && (raw[back] - j).norm() < probe) --back;
    while (fwd + 1 < raw.size() && (raw[fwd] - j).norm() < probe) ++fwd;
    if ((raw[back] - j).norm() < 1e-6 || (raw[fwd] - j).norm() < 1e-6) continue;
    const PointPx t_in = (j - raw[back]).normalized();
    auto crossIn = [&](const PointPx& d) { return t_in.x() * d.y() - t_in.y() * d.x(); };
    const double chosen = crossIn(raw[fwd] - j);
    std::vector<double> others;
    for (int ei : node.edges) {
      const auto& e = g.edges[static_cast<size_t>(ei)];
      std::vector<PointPx> pts = e.points;
      if (e.a != n) std::reverse(pts.begin(), pts.end());
      size_t k = 0;
      while (k + 1 < pts.size() && (pts[k] - j).norm() < probe) ++k;
      // Skip the edges the path came in by and goes out by.
      if ((pts[k] - raw[back]).norm() < 0.35 * probe || (pts[k] - raw[fwd]).norm() < 0.35 * probe) continue;
      others.push_back(crossIn(pts[k] - j));
    }
    int side;
    if (!others.empty() && std::all_of(others.begin(), others.end(), [&](double o) { return chosen > o; })) side = 1;
    else if (!others.empty() && std::all_of(others.begin(), others.end(), [&](double o) { return chosen < o; })) side = -1;
    else side = chosen >= 0 ? 1 : -1;
    passed.push_back({idx, n, side});
  }

  // Re-centre every point between the lumen's walls at full resolution. Along the normal of
  // the (smoothed) skeleton path: the steepest fall into the dark lumen on one side, the
  // steepest rise out of it on the other. Where both walls are plain and about as strong the
  // middle is the centre. Near a junction the lumen widens into the other branches (and an
  // aneurysm at the apex), so only the wall on the inside of the turn is plain: the centre is
  // one radius in from it, along the wall's own normal (the image gradient), with the radius of
  // the vessel that wall belongs to (the parent before the corner, the branch after it).
  const double step = params_.step_px;
  std::vector<PointPx> path = smoothAlong(resample(raw, step), params_.smoothing_px, step);
  const size_t np = path.size();
  struct Wall {
    bool found = false;
    double u = 0.0;         ///< along the normal, px
    double strength = 0.0;  ///< |gradient| there, grey/px
    PointPx at = PointPx::Zero();
  };
  std::vector<Wall> left(np), right(np);
  std::vector<bool> reliable(np, false);
  std::vector<double> half_width(np, 0.0);
  std::vector<PointPx> centred = path;
  for (size_t i = 0; i < np; ++i) {
    const size_t a = i == 0 ? 0 : i - 1, b = std::min(np - 1, i + 1);
    PointPx t = path[b] - path[a];
    if (t.norm() < 1e-9) continue;
    t.normalize();
    const PointPx n(-t.y(), t.x());
    const double r = std::max(2.0, static_cast<double>(bilinear(distance_, path[i].x(), path[i].y())));
    const double reach = std::max(8.0, 2.2 * r);
    const double du = 0.5;
    const int nu = static_cast<int>(reach / du);
    std::vector<double> f(static_cast<size_t>(2 * nu + 1));
    for (int k = -nu; k <= nu; ++k) {
      const PointPx q = path[i] + (k * du) * n;
      f[static_cast<size_t>(k + nu)] = bilinear(grey_, q.x(), q.y());
    }
    auto dd = [&](int j) { return (f[static_cast<size_t>(j + nu + 1)] - f[static_cast<size_t>(j + nu - 1)]) / (2 * du); };
    // The middle is skipped: a wire lying in the lumen has edges of its own.
    const int skip = static_cast<int>(0.45 * r / du);
    double best_l = 0, best_r = 0;
    int kl = 0, kr = 0;
    for (int k = -nu + 1; k <= nu - 1; ++k) {
      const double d = dd(k);
      if (k <= -skip && d < best_l) { best_l = d; kl = k; }
      if (k >= skip && d > best_r) { best_r = d; kr = k; }
    }
    auto refine = [&](int k) {
      if (k <= -nu + 2 || k >= nu - 2) return double(k);
      const double y0 = dd(k - 1), y1 = dd(k), y2 = dd(k + 1);
      const double den = y0 - 2 * y1 + y2;
      return std::abs(den) > 1e-9 ? k + std::clamp(0.5 * (y0 - y2) / den, -0.5, 0.5) : double(k);
    };
    if (kl != 0) left[i] = {true, refine(kl) * du, -best_l, path[i] + refine(kl) * du * n};
    if (kr != 0) right[i] = {true, refine(kr) * du, best_r, path[i] + refine(kr) * du * n};
    if (left[i].found && right[i].found) {
      const double ratio = std::min(left[i].strength, right[i].strength) / std::max(left[i].strength, right[i].strength);
      half_width[i] = 0.5 * (right[i].u - left[i].u);
      if (ratio > 0.5 && half_width[i] > 0.6 * r && half_width[i] < 1.6 * r) {
        centred[i] = path[i] + (0.5 * (left[i].u + right[i].u)) * n;
        reliable[i] = true;
      }
    }
  }
  auto nearestPathIndex = [&](const PointPx& q) {
    size_t best = 0;
    double bd = kInf;
    for (size_t i = 0; i < np; ++i)
      if ((path[i] - q).norm() < bd) {
        bd = (path[i] - q).norm();
        best = i;
      }
    return best;
  };
  auto median = [](std::vector<double> v) {
    if (v.empty()) return -1.0;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::vector<bool> done(np, false);
  cv::Mat gx, gy;
  cv::Sobel(grey_, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(grey_, gy, CV_32F, 0, 1, 3, 0.125);
  for (const Passed& pj : passed) {
    const auto& node = g.nodes[static_cast<size_t>(pj.node)];
    const size_t jc = nearestPathIndex(raw[pj.raw_index]);
    // The zone: three junction radii each way (the widening at a junction reaches about as far
    // as the branches' lumens overlap, and an apex aneurysm's neck a little farther).
    const double zone = std::max(3.0 * node.radius_px, 20.0);
    const size_t span = static_cast<size_t>(std::ceil(zone / step));
    const size_t z0 = jc > span ? jc - span : 0, z1 = std::min(np - 1, jc + span);
    // Radius and direction of the parent (before) and the branch (after), from plain points.
    std::vector<double> hb, ha;
    std::vector<PointPx> cb, ca;
    const size_t look = span;
    for (size_t k = z0; k-- > 0 && hb.size() < look;) if (reliable[k]) { hb.push_back(half_width[k]); cb.push_back(centred[k]); }
    for (size_t k = z1 + 1; k < np && ha.size() < look; ++k) if (reliable[k]) { ha.push_back(half_width[k]); ca.push_back(centred[k]); }
    if (hb.size() < 3 || ha.size() < 3) continue;
    const double r_before = median(hb), r_after = median(ha);
    // Directions from the plain points nearest the zone (the branches curve farther on).
    const size_t nd = std::min<size_t>({cb.size(), ca.size(), static_cast<size_t>(std::ceil(24.0 / step))}) - 1;
    const PointPx t_before = (cb.front() - cb[nd]).normalized();  // towards the junction
    const PointPx t_after = (ca[nd] - ca.front()).normalized();   // away from it
    const PointPx n_before(-t_before.y(), t_before.x()), n_after(-t_after.y(), t_after.x());
    // The inner wall through the zone, and its normal (the image gradient) at each point.
    std::vector<size_t> idx;
    std::vector<PointPx> wall_at, wall_n;
    for (size_t i = z0; i <= z1; ++i) {
      const Wall& w = pj.side > 0 ? right[i] : left[i];
      if (!w.found) continue;
      PointPx gdir(bilinear(gx, w.at.x(), w.at.y()), bilinear(gy, w.at.x(), w.at.y()));
      if (gdir.norm() < 1e-6) continue;
      idx.push_back(i);
      wall_at.push_back(w.at);
      wall_n.push_back(gdir.normalized());
    }
    if (idx.size() < 5) continue;
    // Noise moves single wall points: a running median over 5 of them.
    {
      std::vector<PointPx> at = wall_at, nn = wall_n;
      for (size_t k = 2; k + 2 < idx.size(); ++k) {
        std::vector<double> xs, ys, nxs, nys;
        for (size_t q = k - 2; q <= k + 2; ++q) {
          xs.push_back(wall_at[q].x());
          ys.push_back(wall_at[q].y());
          nxs.push_back(wall_n[q].x());
          nys.push_back(wall_n[q].y());
        }
        at[k] = PointPx(median(xs), median(ys));
        nn[k] = PointPx(median(nxs), median(nys)).normalized();
      }
      wall_at = at;
      wall_n = nn;
    }
    // Whose wall: the parent's, the branch's or the corner between; the radius goes from the
    // parent's to the branch's as the wall's normal turns from the one to the other.
    const double turn_all = std::acos(std::clamp(std::abs(n_before.dot(n_after)), 0.0, 1.0));
    for (size_t k = 0; k < idx.size(); ++k) {
      const size_t i = idx[k];
      const double turn_here = std::acos(std::clamp(std::abs(wall_n[k].dot(n_before)), 0.0, 1.0));
      const double f = turn_all > 1e-3 ? std::clamp(turn_here / turn_all, 0.0, 1.0) : (i < jc ? 0.0 : 1.0);
      const double r = (1 - f) * r_before + f * r_after;
      centred[i] = wall_at[k] - r * wall_n[k];  // the lumen is dark: the gradient points out of it
      done[i] = true;
    }
  }
  // Points with neither: interpolate the correction of the neighbouring centred ones.
  auto good = [&](size_t k) { return reliable[k] || done[k]; };
  for (size_t i = 0; i < np; ++i) {
    if (good(i)) continue;
    size_t a = i, b = i;
    while (a > 0 && !good(a)) --a;
    while (b + 1 < np && !good(b)) ++b;
    if (good(a) && good(b) && b > a) {
      const double f = double(i - a) / double(b - a);
      centred[i] = path[i] + (1 - f) * (centred[a] - path[a]) + f * (centred[b] - path[b]);
    } else if (good(a)) {
      centred[i] = path[i] + (centred[a] - path[a]);
    } else if (good(b)) {
      centred[i] = path[i] + (centred[b] - path[b]);
    }
  }
  // Centres taken from a wall follow the wall's shape and may fall back along the path at a
  // corner: keep only points that advance, then smooth lightly.
  std::vector<PointPx> ordered{centred.front()};
  for (size_t i = 1; i < np; ++i) {
    const PointPx tdir = (path[std::min(np - 1, i + 1)] - path[i - 1]).normalized();
    if ((centred[i] - ordered.back()).dot(tdir) > 0.25 * step || i + 1 == np) ordered.push_back(centred[i]);
  }
  // A running median (7 points) takes out single wrong walls (noise), then the smoothing.
  std::vector<PointPx> even = resample(ordered, step);
  std::vector<PointPx> med = even;
  for (size_t i = 3; i + 3 < even.size(); ++i) {
    std::vector<double> xs, ys;
    for (size_t k = i - 3; k <= i + 3; ++k) {
      xs.push_back(even[k].x());
      ys.push_back(even[k].y());
    }
    med[i] = PointPx(median(xs), median(ys));
  }
  std::vector<PointPx> final_pts = smoothAlong(med, params_.smoothing_px, step);
  final_pts = resample(final_pts, step);

  PlannedRoute out;
  out.points_px = final_pts;
  out.tip_px = tip_px;
  out.tip_snap_px = tip.distance;
  out.target_clicked_px = target_px;
  out.target_px = final_pts.back();
  out.target_snap_px = (target_px - out.target_px).norm();
  out.length_px = polylineLength(final_pts);

  // Each bifurcation sits at the corner where the parent's centreline meets the branch's: the
  // skeleton's junction lies ahead of it in the widening, and the route point nearest to the
  // junction is just past it; the corner is the route's sharpest turn before that point.
  std::vector<double> s_final(final_pts.size(), 0.0);
  for (size_t i = 1; i < final_pts.size(); ++i) s_final[i] = s_final[i - 1] + (final_pts[i] - final_pts[i - 1]).norm();
  for (size_t k = 0; k < passed.size(); ++k) {
    const auto& node = g.nodes[static_cast<size_t>(passed[k].node)];
    size_t near_i = 0;
    double near_d = kInf;
    for (size_t i = 0; i < final_pts.size(); ++i)
      if ((final_pts[i] - node.p).norm() < near_d) {
        near_d = (final_pts[i] - node.p).norm();
        near_i = i;
      }
    // The corner lies before that point: the junction sits in the crotch, about a junction
    // radius (the largest disc inside the widening) beyond it. Erring early is the safe side:
    // the servo then turns the J tip and gates its advance a little before the branches part.
    size_t best_i = near_i;
    while (best_i > 0 && s_final[best_i] > s_final[near_i] - 1.25 * node.radius_px - kBifurcationEarlyPx) --best_i;
    if (s_final[best_i] <= 0 || s_final[best_i] >= s_final.back()) continue;
    out.bifurcations.push_back({s_final[best_i], final_pts[best_i], passed[k].side});
  }
  return out;
}

}  // namespace endoservo::roadmap
