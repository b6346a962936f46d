// endoservo-sim end to end: the app runs a scripted scenario for a few seconds and records what
// it publishes into an LCM log (LCM's file:// provider, so no multicast route is needed); the
// log is read back through libs/messaging and checked: frames that decode, a true tip for each
// frame, force readings, master commands following the script. And the app's refusal, with a
// message naming the interface, to host drives on a CAN interface that is not there.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "endoservo_lcm/force_reading_t.hpp"
#include "endoservo_lcm/frame_t.hpp"
#include "endoservo_lcm/master_command_t.hpp"
#include "endoservo_lcm/tip_truth_t.hpp"

#ifndef ENDOSERVO_SIM_APP
#error "ENDOSERVO_SIM_APP (path of endoservo-sim) must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;

struct RunResult {
  int exit_code = -1;
  std::string output;
};

RunResult runApp(const std::string& args) {
  const fs::path out = fs::temp_directory_path() / ("sim_app_" + std::to_string(getpid()) + ".txt");
  const std::string cmd = std::string(ENDOSERVO_SIM_APP) + " " + args + " > " + out.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  fs::remove(out);
  return r;
}

TEST(SimApp, PublishesFramesTruthForceAndTheScriptIntoALog) {
  const fs::path log = fs::temp_directory_path() / ("sim_app_" + std::to_string(getpid()) + ".lcm");
  fs::remove(log);
  // The scenario's first second is the dead-man released, then a push at 7.5 mm/s.
  const RunResult run = runApp("--scenario teleop_task_a --publish-master --duration 3 --size 320x240 "
                               "--set 'messaging.lcm_url=file://" + log.string() + "?mode=w'");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ASSERT_TRUE(fs::exists(log)) << run.output;

  const auto mcfg = endoservo::messaging::MessagingConfig::fromConfig(
      endoservo::core::ConfigDocument::load(endoservo::core::defaultConfigPath("messaging.yaml"))
          .section("messaging"));
  endoservo::messaging::Bus bus("file://" + log.string() + "?speed=0");
  std::map<int64_t, double> frame_seq_to_tip_x;
  int frames = 0, truths = 0, forces = 0, masters = 0, pressed = 0, released_after_press = 0;
  int64_t last_frame_seq = -1;
  bool sequences_consecutive = true, truth_matches_frame = true, tip_visible = true;
  double last_inserted_mm = 0.0, largest_force_n = 0.0, previous_spacing_mm = 0.0;
  bus.subscribe<endoservo_lcm::frame_t>(mcfg.channels.frame, [&](const endoservo_lcm::frame_t& f, const auto&) {
    const auto img = endoservo::messaging::decodeFrame(f);
    EXPECT_EQ(img.width(), 320);
    EXPECT_EQ(img.height(), 240);
    // The simulator knows its geometry: every frame carries the same mm per px.
    EXPECT_GT(f.pixel_spacing_mm, 0.0);
    if (frames > 0) {
      EXPECT_EQ(f.pixel_spacing_mm, previous_spacing_mm);
    }
    previous_spacing_mm = f.pixel_spacing_mm;
    sequences_consecutive = sequences_consecutive && f.sequence == last_frame_seq + 1;
    last_frame_seq = f.sequence;
    ++frames;
  });
  bus.subscribe<endoservo_lcm::tip_truth_t>(mcfg.channels.tip_truth, [&](const endoservo_lcm::tip_truth_t& t, const auto&) {
    truth_matches_frame = truth_matches_frame && t.frame_sequence == last_frame_seq;
    tip_visible = tip_visible && t.visible;
    last_inserted_mm = t.inserted_length_mm;
    ++truths;
  });
  bus.subscribe<endoservo_lcm::force_reading_t>(mcfg.channels.force_reading, [&](const endoservo_lcm::force_reading_t& f, const auto&) {
    EXPECT_EQ(f.status, endoservo_lcm::force_reading_t::STATUS_OK);
    largest_force_n = std::max(largest_force_n, f.proximal_force_n);
    ++forces;
  });
  bus.subscribe<endoservo_lcm::master_command_t>(mcfg.channels.master_command, [&](const endoservo_lcm::master_command_t& m, const auto&) {
    if (masters == 0) {
      EXPECT_EQ(m.mode_request, endoservo_lcm::master_command_t::MODE_TELEOP);
    }
    if (m.deadman_pressed) {
      ++pressed;
      EXPECT_DOUBLE_EQ(m.push_pull_velocity_mm_s, 7.5);
    } else if (pressed > 0) {
      ++released_after_press;
    }
    ++masters;
  });
  while (bus.handle(1000) != endoservo::messaging::Bus::HandleResult::kEndOfInput) {
  }
  fs::remove(log);
  // 3 s at 30 fps, 100 Hz force and master: generous floors for a loaded machine (the app
  // paces in real time and resynchronises after a stall rather than bursting).
  EXPECT_GE(frames, 30) << run.output;
  EXPECT_EQ(truths, frames);
  EXPECT_TRUE(sequences_consecutive);
  EXPECT_TRUE(truth_matches_frame);
  EXPECT_TRUE(tip_visible);
  EXPECT_GE(forces, 100);
  EXPECT_GE(masters, 100);
  EXPECT_GT(pressed, 50);              // the push segment
  EXPECT_EQ(released_after_press, 0);  // the script's release comes after 27 s
  // With --bus none the axes follow the script: about 2 s of 7.5 mm/s.
  EXPECT_GT(last_inserted_mm, 5.0 + 10.0);
  EXPECT_LT(last_inserted_mm, 5.0 + 20.0);
  EXPECT_GT(largest_force_n, 0.01);
}

TEST(SimApp, AMissingCanInterfaceIsNamed) {
  const RunResult run = runApp("--bus nosuchcan7 --duration 1 --set messaging.lcm_url=memq://");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("nosuchcan7"), std::string::npos) << run.output;
}

TEST(SimApp, ConfigMistakesAreNamed) {
  const RunResult typo = runApp("--set sim.frame_rate_hz=0 --duration 1 --set messaging.lcm_url=memq://");
  EXPECT_EQ(typo.exit_code, 1);
  EXPECT_NE(typo.output.find("sim.frame_rate_hz"), std::string::npos) << typo.output;
  const RunResult scenario = runApp("--scenario no_such_scenario --duration 1 --set messaging.lcm_url=memq://");
  EXPECT_EQ(scenario.exit_code, 1);
  EXPECT_NE(scenario.output.find("no_such_scenario"), std::string::npos) << scenario.output;
  const RunResult size = runApp("--size 640by480");
  EXPECT_EQ(size.exit_code, 2) << size.output;
}

}  // namespace
