#pragma once
// The slave as the terminal sees it, all in one process: CanopenSlaveAxes (the master, with the
// project's config/axes.yaml) and two virtual drives, each with its own real-time thread, on
// an in-process bus. The test is the control loop: it calls poll()/setVelocity() itself.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <thread>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"
#include "control_loop.hpp"

namespace endoservo::vdrive::testing {

/// Waits on conditions are generous (a loaded CI machine); they bound a hang, not a speed.
constexpr std::chrono::milliseconds kWaitLimit{5000};

/// config/axes.yaml with the master's liveness limits widened: on a loaded CI machine (ctest
/// -j2 beside builds) a test thread can miss 150 ms of schedule, and a drive would then
/// rightly stop for a terminal that only looked dead. The scenarios check what is detected
/// and what stops, not the production margins.
inline axes::AxesConfig loadAxesConfig() {
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("axes.yaml"));
  doc.applyOverride("canopen.heartbeat_missed_periods=8");  // 400 ms
  doc.applyOverride("canopen.tpdo_missed_periods=20");      // 400 ms
  doc.applyOverride("canopen.sdo_timeout_ms=1000");
  return axes::AxesConfig::fromConfig(doc);
}

class AxesRig {
 public:
  AxesRig() : config_(loadAxesConfig()) {
    spdlog::set_level(spdlog::level::warn);
    can::FilterSet drive_filters;
    drive_filters.error_mask = 0;  // error frames are the terminal's business
    for (canopen::NodeId node : {config_.push_pull.node_id, config_.rotation.node_id}) {
      endpoints_.push_back(bus_.connect("drive-" + std::to_string(node), drive_filters));
      DriveConfig c;
      c.node_id = node;
      drives_.push_back(std::make_unique<VirtualDrive>(*endpoints_.back(), c));
    }
    master_end_ = bus_.connect("terminal");
    axes_ = std::make_unique<axes::CanopenSlaveAxes>(*master_end_, config_);
    loop_ = std::make_unique<ControlLoop>(*axes_);
    for (auto& d : drives_) runners_.push_back(std::make_unique<DriveRunner>(*d));
  }
  ~AxesRig() {
    for (auto& r : runners_) r->stop();
  }

  axes::CanopenSlaveAxes& axes() { return *axes_; }
  ControlLoop& loop() { return *loop_; }
  can::InProcessBus& bus() { return bus_; }
  const axes::AxesConfig& config() const { return config_; }
  VirtualDrive& pushPullDrive() { return *drives_[0]; }
  VirtualDrive& rotationDrive() { return *drives_[1]; }
  bool drivesRunning() const { return runners_[0]->running() && runners_[1]->running(); }

  /// Drive positions in the axes' units (mm, deg), from the drives themselves.
  double drivePushPull_mm() {
    return pushPullDrive().status().position_inc / config_.push_pull.scale.counts_per_unit;
  }
  double driveRotation_deg() {
    return rotationDrive().status().position_inc / config_.rotation.scale.counts_per_unit;
  }

  /// Runs the control loop for `duration` commanding the given velocities; returns the
  /// integral of the velocities the axes reported sending (mm, deg).
  std::pair<double, double> command(double pp_mm_s, double rot_deg_s,
                                    std::chrono::milliseconds duration) {
    const ControlLoop::Travel t = loop_->command(pp_mm_s, rot_deg_s, duration);
    return {t.push_pull_mm, t.rotation_deg};
  }

  /// Polls the axes until `done` or kWaitLimit; returns whether `done` came true.
  bool pollUntil(const std::function<bool(const axes::SlaveState&)>& done) {
    return loop_->pollUntil(done, kWaitLimit);
  }
  /// Waits (without polling the master) until `done` or kWaitLimit.
  static bool waitFor(const std::function<bool()>& done) {
    const int64_t end = core::monotonicUtime() + kWaitLimit.count() * 1000;
    while (core::monotonicUtime() < end) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  axes::AxesConfig config_;
  can::InProcessBus bus_{"inproc"};
  std::vector<std::unique_ptr<can::InProcessBus::Endpoint>> endpoints_;
  std::unique_ptr<can::InProcessBus::Endpoint> master_end_;
  std::vector<std::unique_ptr<VirtualDrive>> drives_;
  std::unique_ptr<axes::CanopenSlaveAxes> axes_;
  std::unique_ptr<ControlLoop> loop_;
  std::vector<std::unique_ptr<DriveRunner>> runners_;
};

}  // namespace endoservo::vdrive::testing
