#pragma once
// The centreline graph traced from a one-pixel skeleton of the vessel mask: end pixels and
// clusters of junction pixels are its nodes, the lines of pixels between them its edges.
#include <cstdint>

#include <opencv2/core.hpp>

#include "endoservo/roadmap/planner.hpp"

namespace endoservo::roadmap::internal {

/// 8-neighbour offsets in circular order (for the crossing number).
constexpr int kNx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kNy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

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

/// The graph of skeleton `sk` (analysis px, `ds` full-size px each), points in full-size px;
/// node radii from `distance_full` (CV_32F, full size).
CentrelineGraph traceGraph(const Skeleton& sk, double ds, const cv::Mat& distance_full);

/// Each node's list of edges from the edges' ends.
void rebuildAdjacency(CentrelineGraph& g);

}  // namespace endoservo::roadmap::internal
