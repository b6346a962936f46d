#pragma once
// A timetable of injected faults for a run of virtual drives, written on a command line as
// "[NODE:]FAULT@SECONDS" to inject and "[NODE:]FAULT@SECONDS/clear" to clear, e.g.
// "2:overcurrent@3.5" (node 2, 3.5 s after start), "silent@10" (every drive).
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace endoservo::vdrive {

struct FaultAction {
  int64_t at_us = 0;         ///< after the start of the run
  canopen::NodeId node = 0;  ///< 0: every drive
  InjectedFault fault = InjectedFault::kOvercurrent;
  bool clear = false;        ///< clear instead of inject
  std::string text;          ///< as written, for logs
};

/// Parses one action; throws VdriveError naming the text and what is wrong with it.
FaultAction parseFaultAction(const std::string& text);
/// "[NODE:]FAULT[/clear]" without a time (an action taken on an event, e.g. a signal).
FaultAction parseUntimedFaultAction(const std::string& text);

/// Actions sorted by time (stable: equal times keep their order).
class FaultSchedule {
 public:
  void add(FaultAction action);
  /// The actions due at `elapsed_us` that have not been taken yet, in order.
  std::vector<FaultAction> takeDue(int64_t elapsed_us);
  /// Time of the next action not taken, or -1 when there is none.
  int64_t nextDueUs() const;

 private:
  std::vector<FaultAction> actions_;
  std::size_t next_ = 0;
};

}  // namespace endoservo::vdrive
