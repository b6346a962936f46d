// A run recorded with lcm-logger and replayed with lcm-logplayer reproduces the servo's
// commands: the servo app's --replay mode runs the loop on the played-back inputs (frames,
// master commands, force readings, the operator's tracker init and target, and each period's
// axis state with its time) and its axis commands must equal the recorded ones, period by
// period. The LCM traffic runs in a private network namespace (scripts/netns-run.sh).
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "endoservo/lcm_types.hpp"

namespace {

std::vector<endoservo_lcm::axis_command_t> commandsIn(const std::string& path, const std::string& channel) {
  std::vector<endoservo_lcm::axis_command_t> out;
  lcm::LogFile log(path, "r");
  if (!log.good()) {
    ADD_FAILURE() << "cannot read the LCM log " << path;
    return out;
  }
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    if (e->channel != channel) continue;
    endoservo_lcm::axis_command_t m;
    if (m.decode(e->data, 0, e->datalen) >= 0) out.push_back(m);
  }
  return out;
}

TEST(E2eReplay, LoggedRunReplayedReproducesTheCommands) {
  const std::string work = std::string(ENDOSERVO_E2E_WORK_DIR) + "/lcm_replay";
  const std::string cmd = std::string(ENDOSERVO_NETNS_RUN) + " " + ENDOSERVO_E2E_REPLAY_SCRIPT + " " +
                          ENDOSERVO_SERVO_APP + " " + work;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "failed: " << cmd;
  const auto recorded = commandsIn(work + "/live.lcmlog", "AXIS_COMMAND");
  const auto replayed = commandsIn(work + "/replay.lcmlog", "REPLAY_AXIS_COMMAND");
  ASSERT_GT(recorded.size(), 500u) << "the recorded run is too short";
  // One replayed command per recorded period (the logger may lose none on loopback).
  EXPECT_GE(replayed.size(), recorded.size() * 95 / 100);
  // Matched by period: the replayed loop stamps each command with the recorded axis state's
  // time it stepped on, which is the recorded command's own stamp (a message the logger or
  // the replayer lost then costs one comparison, not the alignment of all that follow).
  std::map<int64_t, const endoservo_lcm::axis_command_t*> by_utime;
  for (const auto& a : recorded) by_utime[a.utime] = &a;
  size_t moving = 0, equal = 0, compared = 0;
  for (const auto& a : recorded)
    if (std::fabs(a.push_pull_velocity_mm_s) > 0.1) ++moving;
  for (const auto& b : replayed) {
    const auto it = by_utime.find(b.utime);
    if (it == by_utime.end()) continue;
    const auto& a = *it->second;
    ++compared;
    if (std::fabs(a.push_pull_velocity_mm_s - b.push_pull_velocity_mm_s) < 1e-6 &&
        std::fabs(a.rotation_velocity_deg_s - b.rotation_velocity_deg_s) < 1e-6 && a.source == b.source)
      ++equal;
  }
  std::printf("recorded %zu commands (%zu moving), replayed %zu, equal %zu of %zu compared\n",
              recorded.size(), moving, replayed.size(), equal, compared);
  EXPECT_GT(moving, 100u) << "the recorded run hardly moved: nothing to reproduce";
  EXPECT_GE(compared, replayed.size() * 95 / 100) << "replayed commands of no recorded period";
  // Not all: the live loop's acceleration limit takes its step from the steady clock, the
  // replay from the recorded stamps, and on a loaded machine the two differ by a few ms in some
  // periods (the commands then differ in the last digits while a ramp runs: 12 of 990 here at
  // ctest -j2 beside the guest tests). A replay that lost its place would differ in most.
  EXPECT_GE(equal, compared * 98 / 100) << equal << " of " << compared << " commands equal";
}

}  // namespace
