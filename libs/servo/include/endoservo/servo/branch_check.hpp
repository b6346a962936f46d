#pragma once
// The check for a wrong branch: a tip that went past a bifurcation into a branch the route
// does not take is told from the tracked tip, the route and the roadmap's other branches there
// (a tip nearer to one of those than to the route, past the junction), while the tracker still
// follows it; it is pulled back above the junction's gate, where the sweep tries again turning
// the other way round. More entries than kMaxEntries at one bifurcation fail the route.
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "endoservo/servo/route.hpp"
#include "endoservo/servo/servo_params.hpp"
#include "endoservo/servo/stall_recovery.hpp"

namespace endoservo::servo {

/// A tip seen in a branch the route does not take.
struct BranchEntry {
  int bifurcation = -1;      ///< index into the route's bifurcations
  double into_px = 0.0;      ///< how far along the other branch from its junction
  double nearer_px = 0.0;    ///< how much nearer to that branch's centreline than to the route's
  int branch = -1;           ///< index into that bifurcation's other branches
};

class BranchCheck {
 public:
  /// Entries into other branches at one bifurcation before the route fails: each retry sweeps
  /// the other way round, so two retries have tried both turns, and a third one the first again.
  static constexpr int kMaxEntries = 3;

  /// `pullback`: the stall recovery's pull back speed and longest pull, used here alike.
  explicit BranchCheck(const StallParams& pullback) : params_(pullback) {}

  /// A new route: no entries yet, nothing to pull back.
  void newRoute();
  /// A tip nearer to another branch must go on along it by this much (px; past the stub's end
  /// along its last piece) before it is in it: three times the tracked tip's jitter of about a
  /// pixel, a third of the narrowest lumen at 512 px.
  static constexpr double kAdvancePx = 3.0;

  /// The tip at `tip_px`, at arc length `s_px` and `route_distance_px` from the route (one call
  /// a period): the other branch it is in, if any. It is in one when it lies nearer to it than
  /// to the route (nearerTo) and has gone on along it by kAdvancePx since it first did.
  std::optional<BranchEntry> entered(const Route& route, double s_px, const PointPx& tip_px,
                                     double route_distance_px, double gate_px);
  /// The other branch the tip lies nearer to than to the route, if any. Only within the
  /// bifurcations' reach (the gate before to a branch's length past), so a route that comes
  /// back near a junction later is not judged.
  std::optional<BranchEntry> nearerTo(const Route& route, double s_px, const PointPx& tip_px,
                                      double route_distance_px, double gate_px) const;

  /// After an entry: pull back until the progress is at most `to_px`. Returns the failure
  /// note when this bifurcation has seen more than kMaxEntries entries.
  std::optional<std::string> start(const BranchEntry& entry, double entry_at_px, double to_px, double push_mm);
  bool pullingBack() const { return pullback_.has_value(); }
  void cancelPullback() { pullback_.reset(); }
  /// One period of the pull back (only while pullingBack()); the rotation is not turned.
  PullbackStep pull(double progress_px, double push_mm);

  /// Entries on the current route so far.
  int entries() const { return entries_; }

 private:
  struct Pullback {
    int bifurcation;
    double to_px;
    double start_push_mm;
  };

  StallParams params_;
  std::vector<int> entries_at_;  ///< per bifurcation index: entries so far
  int entries_ = 0;
  std::optional<Pullback> pullback_;
  /// The other branch the tip lies nearer to, and the least it was along it since.
  struct Candidate {
    int bifurcation;
    int branch;
    double least_into_px;
  };
  std::optional<Candidate> candidate_;
};

}  // namespace endoservo::servo
