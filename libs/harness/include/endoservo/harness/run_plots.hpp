#pragma once
// The main job's plots, drawn by gnuplot from files any other tool reads too: the loop's
// samples as samples.csv, the marked moments (every stop with its reason, each bifurcation the
// tip passed, the arrival) as marks.csv, the script as plots.gp and the picture as plots.png,
// all in one folder. `gnuplot plots.gp` in that folder draws the picture again.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/supervisor/supervisor.hpp"

namespace endoservo::harness {

/// What a mark on the time axis stands for; each kind has its colour and legend entry.
enum class MarkKind { kHold, kFault, kEStop, kBifurcation, kArrival };

/// A moment of the run marked on every panel of the plots.
struct PlotMark {
  double t_s = 0.0;    ///< seconds from the run's start
  MarkKind kind = MarkKind::kHold;
  std::string label;   ///< short, for the plot: "hold: track lost", "trunk -> upper", "arrived"
  std::string detail;  ///< the whole text (the supervisor's reason text), for marks.csv
};

/// Watches the true tip's vessel segment (tip_truth_t.segment_name) and marks each change of
/// segment: the tip passing a bifurcation, either way.
class SegmentWatch {
 public:
  void observe(double t_s, const std::string& segment_name);
  const std::vector<PlotMark>& passages() const { return passages_; }

 private:
  std::string segment_;
  std::vector<PlotMark> passages_;
};

/// The loop's stops (transitions into hold, fault or e-stop, with the reason's text) and its
/// arrival, as marks; `start_utime` is the run's start in loop time (ClosedLoopRun::startUtime).
std::vector<PlotMark> stopMarks(const std::vector<control::Event>& events, int64_t start_utime);

/// Writes samples.csv (one row per control period: t_s, state, target error px, force N,
/// commanded push mm/s and rotation deg/s, positions), marks.csv (t_s, kind, label, detail), plots.gp
/// and plots.png into `folder`: panels of the tip-to-target error (px), the force (N) with the
/// supervisor's warning and hard-limit lines, the push (mm/s) and the rotation (deg/s) over
/// time in seconds, every mark a vertical line, its label in a strip above the panels and its
/// kind in the legend, legends outside the data. Throws HarnessError without samples,
/// evaluation::WriteError when a file cannot be written, evaluation::PlotError when gnuplot is
/// missing or fails.
void writeRunPlots(const std::filesystem::path& folder, const std::vector<control::Sample>& samples,
                   const std::vector<PlotMark>& marks, const supervisor::Limits& limits,
                   int64_t start_utime);

}  // namespace endoservo::harness
