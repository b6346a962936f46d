// multihost_check: judges a run of scripts/multihost.sh case by case, from what the logger host
// recorded (master commands with their arrival on the segment, the terminal's servo status) and
// the terminal's CAN bus (candump's RPDOs, kernel timestamps; every host shares one clock), and
// prints each case's figures: the master link's one-way delay as the terminal measured it, the
// master -> RPDO delay of the case's dead-man press, and what stopped; for the auto case, the
// tracked tip's distance to the target at auto's start and its least after.
//
//   multihost_check OUT_DIR [CONTROL_PERIOD_MS]
//
// Exit status 0 when every case behaved as expected, 1 naming each case that did not (or a
// missing recording), 2 for a bad command line.
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../realbus/candump_log.hpp"
#include "endoservo_lcm/axis_command_t.hpp"
#include "endoservo_lcm/master_command_t.hpp"
#include "endoservo_lcm/servo_status_t.hpp"

namespace {

using Status = endoservo_lcm::servo_status_t;

/// The shipped link limit (config/supervisor.yaml, supervisor.link_delay_limit_ms).
constexpr int64_t kLinkLimitUs = 250'000;
/// After a press the terminal takes the mode within this (the press's own delay comes on top).
constexpr int64_t kSettleUs = 400'000;
/// After a hold the drives ramp down (axes rate limit): RPDOs later than this must say zero.
constexpr int64_t kRampDownUs = 500'000;
/// The auto case closes when the tracked tip arrives, or comes at least this much nearer the
/// target than at auto's start (a fraction of that distance): a servo that drives the axes away
/// or not at all stays above it, tracker jitter (a px or two) cannot reach it.
constexpr double kAutoApproachFraction = 0.5;
constexpr size_t kCaseCount = 7;

struct Case {
  std::string name, netem;
  int64_t set_utime = 0, press_utime = 0, late_utime = 0, end_utime = 0;
};

struct Command {
  int64_t arrival_utime, utime, sequence;
  bool deadman;
};

struct Rpdo {
  int64_t utime;
  int32_t velocity;
  bool halt;  ///< the controlword's halt bit (CiA 402 bit 8): the terminal's stop
};

std::vector<Case> readCases(const std::string& path) {
  std::vector<Case> out;
  std::ifstream in(path);
  Case c;
  while (in >> c.name >> c.netem >> c.set_utime >> c.press_utime >> c.late_utime >> c.end_utime) out.push_back(c);
  return out;
}

/// RPDO1 of `node` (controlword, target velocity) in a `candump -L` log, in the order sent.
std::vector<Rpdo> readRpdos(const std::string& path, unsigned node) {
  std::vector<Rpdo> out;
  for (const auto& f : endoservo::realbus::withId(endoservo::realbus::readCandumpLog(path), 0x200u + node))
    if (f.frame.dlc == 6)
      out.push_back({f.wall_utime, endoservo::realbus::i32At(f.frame, 2),
                     (endoservo::realbus::u16At(f.frame, 0) & 0x0100u) != 0});
  std::stable_sort(out.begin(), out.end(), [](const Rpdo& a, const Rpdo& b) { return a.utime < b.utime; });
  return out;
}

int64_t median(std::vector<int64_t> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::string ms(int64_t us) {
  char t[32];
  std::snprintf(t, sizeof t, "%.1f", us / 1000.0);
  return t;
}

struct Verdict {
  std::vector<std::string> problems;
  void need(bool ok, const std::string& what) {
    if (!ok) problems.push_back(what);
  }
};

std::string joinReasons(const std::vector<const Status*>& holds) {
  std::string out;
  for (const Status* h : holds) out += (out.empty() ? "" : "; ") + h->reason;
  return out.empty() ? "none" : out;
}

/// The auto case, as on one host: the servo took the axes (AUTO statuses, moving RPDOs) and,
/// while in auto, brought the tracked tip to the target or clearly nearer (distance_to_target_px
/// of the AUTO statuses); the only stop allowed is the arrival. Returns the case's figures.
std::string judgeAuto(const std::vector<Status>& statuses, const std::vector<const Status*>& holds, const Case& c,
                      bool moved, Verdict& v) {
  int auto_statuses = 0;
  bool arrived = false;
  double start_px = -1.0, least_px = -1.0;
  for (const Status& s : statuses) {
    if (s.utime < c.press_utime || s.utime >= c.end_utime) continue;
    const bool in_auto = s.state == Status::STATE_AUTO;
    auto_statuses += in_auto;
    arrived |= s.arrived && s.has_target;
    if (!s.has_target || !in_auto) continue;
    if (start_px < 0) start_px = s.distance_to_target_px;
    least_px = least_px < 0 ? s.distance_to_target_px : std::min(least_px, s.distance_to_target_px);
  }
  v.need(auto_statuses > 0, "the terminal never went to auto");
  v.need(moved, "no RPDO moved the drives in auto");
  v.need(arrived || (start_px > 0 && least_px <= kAutoApproachFraction * start_px),
         "the tip did not arrive nor come clearly nearer the target: " + ms(start_px * 1000) + " px at auto's start, " +
             ms(least_px * 1000) + " px at least");
  for (const Status* h : holds)
    v.need(h->reason_code == Status::REASON_ARRIVED, "auto stopped: " + h->reason);
  char t[160];
  std::snprintf(t, sizeof t, "%s; auto %d statuses, distance to target %.1f -> %.1f px%s", joinReasons(holds).c_str(),
                auto_statuses, start_px, least_px, arrived ? ", arrived" : "");
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: multihost_check OUT_DIR [CONTROL_PERIOD_MS]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const int64_t period_us = argc == 3 ? static_cast<int64_t>(std::atof(argv[2]) * 1000) : 20'000;
  const std::vector<Case> cases = readCases(dir + "/cases.txt");
  if (cases.size() != kCaseCount) {
    std::fprintf(stderr, "multihost_check: %s/cases.txt has %zu cases, not %zu: the run did not finish\n", dir.c_str(),
                 cases.size(), kCaseCount);
    return 1;
  }
  std::vector<Command> commands;
  std::vector<Status> statuses;
  std::vector<int64_t> steps;  ///< the terminal's periods: each publishes one axis command
  lcm::LogFile log(dir + "/lab.lcmlog", "r");
  if (!log.good()) {
    std::fprintf(stderr, "multihost_check: cannot read %s/lab.lcmlog\n", dir.c_str());
    return 1;
  }
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    if (e->channel == "MASTER_COMMAND") {
      endoservo_lcm::master_command_t m;
      if (m.decode(e->data, 0, e->datalen) >= 0)
        commands.push_back({e->timestamp, m.utime, m.sequence, m.deadman_pressed != 0});
    } else if (e->channel == "AXIS_COMMAND") {
      endoservo_lcm::axis_command_t a;
      if (a.decode(e->data, 0, e->datalen) >= 0) steps.push_back(a.utime);
    } else if (e->channel == "SERVO_STATUS") {
      Status s;
      if (s.decode(e->data, 0, e->datalen) >= 0) statuses.push_back(s);
    }
  }
  const std::vector<Rpdo> rpdos = readRpdos(dir + "/candump.log", 1);
  if (commands.empty() || statuses.empty() || rpdos.empty() || steps.empty()) {
    std::fprintf(stderr, "multihost_check: recorded %zu master commands, %zu servo statuses, %zu RPDOs: a host did not run\n",
                 commands.size(), statuses.size(), rpdos.size());
    return 1;
  }

  int64_t segment_gaps = 0;
  for (size_t i = 1; i < commands.size(); ++i)
    segment_gaps += std::max<int64_t>(0, commands[i].sequence - commands[i - 1].sequence - 1);
  std::printf("on the segment (the logger): %zu master commands, %lld missing from their sequence; %zu servo "
              "statuses; the drives: %zu RPDOs\n",
              commands.size(), static_cast<long long>(segment_gaps), statuses.size(), rpdos.size());
  std::printf("%-12s %-24s %-22s %-16s %-9s %s\n", "case", "netem (master's link)", "one-way delay p50/max",
              "master->RPDO", "warnings", "stop");
  int failed = 0;
  for (const Case& c : cases) {
    Verdict v;
    // From the press (or the link's change, when the emulation made it late) and the settling.
    const int64_t from = std::max(c.press_utime, c.set_utime) + kSettleUs, to = c.end_utime;
    std::vector<int64_t> delays;
    int warnings = 0, late = 0, teleop = 0, max_lost = 0;
    for (const Status& s : statuses) {
      if (s.utime < from || s.utime >= to) continue;
      if (s.master_sequence >= 0) delays.push_back(s.master_delay_us);
      warnings += s.link_status == Status::LINK_WARNING;
      late += s.link_status == Status::LINK_LATE;
      teleop += s.state == Status::STATE_TELEOP;
      max_lost = std::max(max_lost, static_cast<int>(s.master_lost));
    }
    // Holds that happened inside the case (the case's own release comes after its end).
    std::vector<const Status*> holds;
    int64_t last_transition = -1;
    for (const Status& s : statuses) {
      if (s.transition_utime == last_transition || s.transition_utime < from || s.transition_utime >= to) continue;
      if (s.state != Status::STATE_HOLD && s.state != Status::STATE_FAULT && s.state != Status::STATE_ESTOP) continue;
      last_transition = s.transition_utime;
      holds.push_back(&s);
    }
    // The press: the first pressed command after a released one, near the case's press.
    int64_t press_to_rpdo = -1;
    for (size_t i = 1; i < commands.size(); ++i) {
      const Command& m = commands[i];
      if (m.utime < c.press_utime - 200'000 || m.utime > c.press_utime + 500'000) continue;
      if (!m.deadman || commands[i - 1].deadman) continue;
      // The drives' start: the first moving RPDO after a still one (the release's ramp down
      // may still be under way when the press is sent).
      for (size_t k = 1; k < rpdos.size(); ++k)
        if (rpdos[k].utime > m.utime && rpdos[k].velocity != 0 && rpdos[k - 1].velocity == 0) {
          press_to_rpdo = rpdos[k].utime - m.utime;
          break;
        }
      break;
    }
    bool moved = false;
    for (const Rpdo& r : rpdos) moved |= r.utime >= from && r.utime < to && r.velocity != 0;

    std::string stop = "none";
    if (c.name.rfind("auto", 0) == 0) {
      stop = judgeAuto(statuses, holds, c, moved, v);
    } else if (c.name == "delay_300ms") {
      const Status* hold = nullptr;
      for (const Status* h : holds)
        if (h->transition_utime >= c.late_utime && h->reason_code == Status::REASON_LINK_LATENCY) hold = h;
      v.need(hold != nullptr, "no hold with LINK_LATENCY after the link went to 300 ms");
      if (hold) {
        // The command it held on: its arrival at the terminal (stamp + measured delay).
        const int64_t arrival = hold->master_utime + hold->master_delay_us;
        const int64_t after_us = hold->transition_utime - arrival;
        // The first command sent on the late link (by its stamp: the logger's own receive times
        // carry the emulation's stalls, the master's stamps do not).
        int64_t first_late_seq = -1;
        for (const Command& m : commands)
          if (m.utime >= c.late_utime) {
            first_late_seq = m.sequence;
            break;
          }
        // The terminal's periods between the arrival and the hold: at most the one under way
        // when the command came (its inputs were taken before it): the next period holds. The
        // emulated guest stretches periods, so they are counted, and the time is reported.
        int steps_between = 0;
        for (int64_t t : steps) steps_between += t > arrival && t < hold->transition_utime;
        int64_t to_halt = -1;  // the late command's arrival -> the first halting RPDO
        for (const Rpdo& r : rpdos)
          if (r.utime > arrival && r.halt) {
            to_halt = r.utime - arrival;
            break;
          }
        v.need(to_halt >= 0, "no halting RPDO after the hold");
        stop = "hold LINK_LATENCY, halting RPDO " + ms(to_halt) + " ms after the late command's arrival; " +
               ms(after_us) + " ms, " + std::to_string(steps_between) +
               " period(s) after the late command (delay " + ms(hold->master_delay_us) + " ms, " +
               "command " + std::to_string(hold->master_sequence - first_late_seq + 1) + " sent on the late link)";
        v.need(hold->master_delay_us > kLinkLimitUs, "the hold's command was not late: " + ms(hold->master_delay_us) + " ms");
        v.need(after_us >= 0 && steps_between <= 1,
               "hold " + ms(after_us) + " ms and " + std::to_string(steps_between) +
                   " periods after the late command's arrival: later than the next period (" + ms(period_us) + " ms)");
        bool stopped = true;
        for (const Rpdo& r : rpdos) stopped &= !(r.utime > hold->transition_utime + kRampDownUs && r.utime < to && r.velocity != 0);
        v.need(stopped, "the drives were still commanded to move after the hold");
        v.need(holds.front() == hold || holds.front()->transition_utime >= c.late_utime,
               "stopped before the link went late: " + holds.front()->reason);
      }
    } else {
      for (const Status* h : holds) stop = (stop == "none" ? "" : stop + "; ") + h->reason;
      const bool stale_after_losses = c.name == "loss_5pct" && !holds.empty() &&
                                      std::all_of(holds.begin(), holds.end(), [](const Status* h) {
                                        return h->reason_code == Status::REASON_LINK_LATENCY &&
                                               h->reason.find("lost") != std::string::npos;
                                      });
      v.need(holds.empty() || stale_after_losses, "stopped in a case that must not stop: " + stop);
      v.need(teleop > 0 && moved, "teleop did not run (teleop statuses " + std::to_string(teleop) + ", moving RPDOs " +
                                      (moved ? "yes" : "no") + ")");
      v.need(late == 0, std::to_string(late) + " statuses graded the link late");
      if (c.name == "delay_150ms") v.need(warnings > 0, "no warning at 150 ms");
      v.need(press_to_rpdo >= 0, "no RPDO moved after the case's press");
    }
    const int64_t p50 = median(delays);
    const int64_t max = delays.empty() ? 0 : *std::max_element(delays.begin(), delays.end());
    std::printf("%-12s %-24s %-22s %-16s %-9d %s (lost in window up to %d)\n", c.name.c_str(), c.netem.c_str(),
                (ms(p50) + " / " + ms(max) + " ms").c_str(),
                press_to_rpdo >= 0 ? (ms(press_to_rpdo) + " ms").c_str() : "-", warnings, stop.c_str(), max_lost);
    for (const std::string& p : v.problems) std::printf("  FAIL %s: %s\n", c.name.c_str(), p.c_str());
    failed += !v.problems.empty();
  }
  std::printf("%s: %zu of %zu cases as expected\n", failed ? "FAILED" : "passed", cases.size() - failed, cases.size());
  return failed ? 1 : 0;
}
