#include "skeleton_graph.hpp"

#include <vector>

#include "image_sampling.hpp"
#include "polyline.hpp"

namespace endoservo::roadmap::internal {
namespace {

/// The skeleton's nodes as pixel sets, and which node each pixel belongs to (-1: none).
struct NodePixels {
  cv::Mat node_of;  ///< CV_32S
  std::vector<std::vector<cv::Point>> pixels;
};

/// Adds the junction pixels 8-connected to (x, y) as one new node.
void collectJunction(const cv::Mat& is_junction, int x, int y, NodePixels& np) {
  const int id = static_cast<int>(np.pixels.size());
  np.pixels.emplace_back();
  std::vector<cv::Point> stack{cv::Point(x, y)};
  np.node_of.at<int>(y, x) = id;
  while (!stack.empty()) {
    const cv::Point p = stack.back();
    stack.pop_back();
    np.pixels[static_cast<size_t>(id)].push_back(p);
    for (int k = 0; k < 8; ++k) {
      const int qx = p.x + kNx[k], qy = p.y + kNy[k];
      if (qx < 0 || qy < 0 || qx >= is_junction.cols || qy >= is_junction.rows) continue;
      if (is_junction.at<uint8_t>(qy, qx) && np.node_of.at<int>(qy, qx) < 0) {
        np.node_of.at<int>(qy, qx) = id;
        stack.emplace_back(qx, qy);
      }
    }
  }
}

// A walk that ends on no node after more than this many px came along a line into a block of
// pixels where lines meet without a pixel of three crossings (Zhang-Suen leaves some where a
// narrow branch meets a wider vessel); shorter ones turned into a corner beside their own node.
constexpr size_t kLostWalkMinPx = 3;
// The block's pixels lie within this of where such a walk ended, analysis px.
constexpr int kBlockReachPx = 2;

/// Ends (one crossing) first, then junctions (three or more crossings, or marked in
/// `block_junction`; adjacent junction pixels are one junction), each also added to g's nodes
/// with its kind.
NodePixels findNodes(const Skeleton& sk, const cv::Mat& block_junction, CentrelineGraph& g) {
  const int w = sk.on.cols, h = sk.on.rows;
  NodePixels np{cv::Mat(h, w, CV_32S, cv::Scalar(-1)), {}};
  CentrelineGraph::Node nd;
  cv::Mat is_junction = cv::Mat::zeros(h, w, CV_8U);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!sk.at(x, y)) continue;
      const int c = sk.crossings(x, y);
      if (sk.neighbours(x, y) <= 1 || c == 1) {
        np.node_of.at<int>(y, x) = static_cast<int>(np.pixels.size());
        np.pixels.push_back({cv::Point(x, y)});
        nd.kind = CentrelineGraph::NodeKind::kEnd;
        g.nodes.push_back(nd);
      } else if (c >= 3 || block_junction.at<uint8_t>(y, x)) {
        is_junction.at<uint8_t>(y, x) = 1;
      }
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!is_junction.at<uint8_t>(y, x) || np.node_of.at<int>(y, x) >= 0) continue;
      collectJunction(is_junction, x, y, np);
      nd.kind = CentrelineGraph::NodeKind::kJunction;
      g.nodes.push_back(nd);
    }
  return np;
}

PointPx fullSize(const cv::Point& p, double ds) { return PointPx(ds * (p.x + 0.5), ds * (p.y + 0.5)); }

/// Each node at the mean of its pixels, with the lumen radius there.
void placeNodes(const NodePixels& np, double ds, const cv::Mat& distance_full, CentrelineGraph& g) {
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    PointPx c = PointPx::Zero();
    for (const cv::Point& p : np.pixels[i]) c += fullSize(p, ds);
    g.nodes[i].p = c / static_cast<double>(np.pixels[i].size());
    g.nodes[i].radius_px = bilinear(distance_full, g.nodes[i].p.x(), g.nodes[i].p.y());
  }
}

/// The node pixel next to `cur` (not `prev`) that ends an edge from node `from`: any node but
/// `from` itself right away. x < 0 when there is none.
cv::Point neighbourNode(const Skeleton& sk, const NodePixels& np, const cv::Point& cur, const cv::Point& prev,
                        int from, size_t walked) {
  for (int m = 0; m < 8; ++m) {
    const int rx = cur.x + kNx[m], ry = cur.y + kNy[m];
    if (!sk.at(rx, ry) || (rx == prev.x && ry == prev.y)) continue;
    const int nr = np.node_of.at<int>(ry, rx);
    if (nr >= 0 && (nr != from || walked > 3)) return {rx, ry};
  }
  return {-1, -1};
}

/// The next unvisited line pixel after `cur`, 4-neighbours first (Zhang-Suen leaves some
/// corners); x < 0 when there is none.
cv::Point nextLinePixel(const Skeleton& sk, const NodePixels& np, const cv::Mat& visited, const cv::Point& cur) {
  for (int pass = 0; pass < 2; ++pass)
    for (int m = pass; m < 8; m += 2) {
      const int rx = cur.x + kNx[m], ry = cur.y + kNy[m];
      if (!sk.at(rx, ry) || visited.at<uint8_t>(ry, rx) || np.node_of.at<int>(ry, rx) >= 0) continue;
      return {rx, ry};
    }
  return {-1, -1};
}

struct Walk {
  std::vector<cv::Point> path;
  int end_node = -1;  ///< -1: the walk ended on no node
};

/// Along line pixels from node `from`'s pixel `start` through `q` to the next node.
Walk walkEdge(const Skeleton& sk, const NodePixels& np, cv::Mat& visited, int from, cv::Point start, cv::Point q) {
  Walk walk{{start, q}, -1};
  visited.at<uint8_t>(q.y, q.x) = 1;
  cv::Point prev = start, cur = q;
  for (int guard = 0; guard < sk.on.cols * sk.on.rows; ++guard) {
    const cv::Point node = neighbourNode(sk, np, cur, prev, from, walk.path.size());
    if (node.x >= 0) {
      walk.path.push_back(node);
      walk.end_node = np.node_of.at<int>(node.y, node.x);
      return walk;
    }
    const cv::Point next = nextLinePixel(sk, np, visited, cur);
    if (next.x < 0) break;  // a corner beside the walk's own node, or a block of line pixels
    visited.at<uint8_t>(next.y, next.x) = 1;
    walk.path.push_back(next);
    prev = cur;
    cur = next;
  }
  return walk;
}

/// A walk that ended on no node (it turned into a corner of the thinned line beside its own
/// node) leaves its pixels free, so that the walk from the edge's other node passes them.
void unvisit(const Walk& walk, cv::Mat& visited) {
  for (size_t i = 1; i < walk.path.size(); ++i) visited.at<uint8_t>(walk.path[i].y, walk.path[i].x) = 0;
}

CentrelineGraph::Edge edgeOf(const Walk& walk, int a, double ds, const CentrelineGraph& g) {
  CentrelineGraph::Edge e;
  e.a = a;
  e.b = walk.end_node;
  for (const cv::Point& p : walk.path) e.points.push_back(fullSize(p, ds));
  e.points.front() = g.nodes[static_cast<size_t>(e.a)].p;
  e.points.back() = g.nodes[static_cast<size_t>(e.b)].p;
  e.length_px = polylineLength(e.points);
  return e;
}

/// The graph with the junctions found and those of `block_junction`; where walks were lost in
/// a block of line pixels, `lost_at` gets their last pixels.
CentrelineGraph traceWith(const Skeleton& sk, double ds, const cv::Mat& distance_full, const cv::Mat& block_junction,
                          std::vector<cv::Point>& lost_at) {
  CentrelineGraph g;
  const NodePixels np = findNodes(sk, block_junction, g);
  placeNodes(np, ds, distance_full, g);
  // Edges: walk from every node pixel along line pixels to the next node.
  cv::Mat visited = cv::Mat::zeros(sk.on.rows, sk.on.cols, CV_8U);
  for (size_t a = 0; a < np.pixels.size(); ++a)
    for (const cv::Point& start : np.pixels[a])
      for (int k = 0; k < 8; ++k) {
        const cv::Point q(start.x + kNx[k], start.y + kNy[k]);
        if (!sk.at(q.x, q.y) || visited.at<uint8_t>(q.y, q.x)) continue;
        if (np.node_of.at<int>(q.y, q.x) >= 0) continue;  // node next to node: junction clusters merge
        const Walk walk = walkEdge(sk, np, visited, static_cast<int>(a), start, q);
        if (walk.end_node >= 0) g.edges.push_back(edgeOf(walk, static_cast<int>(a), ds, g));
        else {
          unvisit(walk, visited);
          if (walk.path.size() > kLostWalkMinPx) lost_at.push_back(walk.path.back());
        }
      }
  rebuildAdjacency(g);
  return g;
}

/// The pixels of three or more neighbours near where walks were lost: a block where lines meet.
cv::Mat blocksAt(const Skeleton& sk, const std::vector<cv::Point>& lost_at) {
  cv::Mat block = cv::Mat::zeros(sk.on.rows, sk.on.cols, CV_8U);
  for (const cv::Point& p : lost_at)
    for (int dy = -kBlockReachPx; dy <= kBlockReachPx; ++dy)
      for (int dx = -kBlockReachPx; dx <= kBlockReachPx; ++dx)
        if (sk.at(p.x + dx, p.y + dy) && sk.neighbours(p.x + dx, p.y + dy) >= 3)
          block.at<uint8_t>(p.y + dy, p.x + dx) = 1;
  return block;
}

}  // namespace

CentrelineGraph traceGraph(const Skeleton& sk, double ds, const cv::Mat& distance_full) {
  std::vector<cv::Point> lost_at;
  const cv::Mat none = cv::Mat::zeros(sk.on.rows, sk.on.cols, CV_8U);
  CentrelineGraph g = traceWith(sk, ds, distance_full, none, lost_at);
  if (lost_at.empty()) return g;
  // Once more with those blocks as junctions, so that the walks into them end there.
  std::vector<cv::Point> still_lost;
  return traceWith(sk, ds, distance_full, blocksAt(sk, lost_at), still_lost);
}

void rebuildAdjacency(CentrelineGraph& g) {
  for (auto& n : g.nodes) n.edges.clear();
  for (size_t i = 0; i < g.edges.size(); ++i) {
    g.nodes[static_cast<size_t>(g.edges[i].a)].edges.push_back(static_cast<int>(i));
    if (g.edges[i].b != g.edges[i].a) g.nodes[static_cast<size_t>(g.edges[i].b)].edges.push_back(static_cast<int>(i));
  }
}

}  // namespace endoservo::roadmap::internal
