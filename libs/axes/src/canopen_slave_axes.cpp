#include "endoservo/axes/canopen_slave_axes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "endoservo/canopen/objects.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"

namespace endoservo::axes {

namespace {

using canopen::cia402::DriveState;
using canopen::cia402::Goal;
using std::chrono::milliseconds;

canopen::Master makeMaster(can::Bus& bus, const AxesConfig& c, core::Clock& clock) {
  if (c.push_pull.node_id == c.rotation.node_id) {
    throw AxesError("axes: push_pull and rotation have the same node id " +
                    std::to_string(c.push_pull.node_id));
  }
  if (c.clamp_node_id != c.push_pull.node_id && c.clamp_node_id != c.rotation.node_id) {
    throw AxesError("axes: the clamp's node " + std::to_string(c.clamp_node_id) +
                    " is not one of the axes' drives");
  }
  c.push_pull.limits.validate("push_pull");
  c.rotation.limits.validate("rotation");
  try {
    return canopen::Master(bus, c.master, {c.push_pull.node_id, c.rotation.node_id}, clock);
  } catch (const std::invalid_argument& e) {
    throw AxesError(std::string("axes: ") + e.what());
  }
}

const char* unitOf(AxisId a) { return a == AxisId::kPushPull ? "mm" : "deg"; }

}  // namespace

CanopenSlaveAxes::CanopenSlaveAxes(can::Bus& bus, AxesConfig config, core::Clock& clock)
    : config_(std::move(config)), master_(makeMaster(bus, config_, clock)) {}

namespace {
/// enable() waits this much beyond the enable's own deadline, so that the error thrown is the
/// enable's (with the drives' states), not the wait's.
constexpr std::chrono::milliseconds kEnableWaitMargin{100};
}  // namespace

void CanopenSlaveAxes::rethrow(const std::string& action) const {
  try {
    throw;
  } catch (const canopen::Error& e) {
    throw AxesError("axes: " + action + ": " + e.what());
  } catch (const AxesError&) {
    throw;
  } catch (const std::exception& e) {
    throw AxesError("axes: " + action + ": " + e.what());
  }
}

void CanopenSlaveAxes::bringUp() {
  spdlog::info("axes: bring-up on {} (push_pull node {}, rotation node {})", master_.bus().name(),
               config_.push_pull.node_id, config_.rotation.node_id);
  try {
    master_.resetAndWaitBootUp();
    for (const AxisConfig* a : {&config_.push_pull, &config_.rotation}) {
      master_.configureNode(a->node_id, a->scale.toUnsignedCounts(a->limits.max_acceleration),
                            a->scale.toUnsignedCounts(a->quick_stop_deceleration));
    }
    master_.startNodes();
  } catch (...) {
    rethrow("bring-up");
  }
  brought_up_ = true;
  clamp_mask_written_ = false;
  safety_stop_reason_.clear();
  spdlog::info("axes: both drives operational");
}

void CanopenSlaveAxes::beginEnable() {
  if (!brought_up_) bringUp();
  master_.poll();
  checkSafety();
  if (!safety_stop_reason_.empty()) {
    throw AxesError("axes: cannot enable: " + safety_stop_reason_ + " (resetFaults() first)");
  }
  spdlog::info("axes: enable");
  for (AxisRuntime& r : runtime_) r = {};
  try {
    for (const AxisConfig* a : {&config_.push_pull, &config_.rotation}) {
      master_.setHalt(a->node_id, false);
      master_.setTargetVelocity(a->node_id, 0);
      master_.setGoal(a->node_id, Goal::kOperationEnabled);
    }
  } catch (...) {
    rethrow("enable");
  }
  enable_deadline_utime_ = master_.clock().monotonicUtime() + config_.state_timeout_ms * 1000;
  followEnable();
}

void CanopenSlaveAxes::enable() {
  beginEnable();
  try {
    master_.waitUntil(
        [&] {
          checkSafety();   // a drive that faults or is lost meanwhile ends the wait at once
          followEnable();  // throws, with the drives' states, when out of time
          if (!safety_stop_reason_.empty())
            throw AxesError("axes: enable aborted: " + safety_stop_reason_ + driveStates());
          return !enabling();
        },
        milliseconds(config_.state_timeout_ms) + kEnableWaitMargin, "enable both drives");
  } catch (...) {
    enable_deadline_utime_ = 0;
    rethrow("enable");
  }
}

void CanopenSlaveAxes::followEnable() {
  if (!enabling()) return;
  if (!safety_stop_reason_.empty()) {
    enable_deadline_utime_ = 0;  // the stop says why
    return;
  }
  const int64_t now = master_.clock().monotonicUtime();
  if (master_.node(config_.push_pull.node_id).goal_reached && master_.node(config_.rotation.node_id).goal_reached) {
    enable_deadline_utime_ = 0;
    last_command_utime_ = now;
    spdlog::info("axes: both drives operation enabled");
    return;
  }
  if (now < enable_deadline_utime_) return;
  enable_deadline_utime_ = 0;
  const std::string why = "enable both drives: not done within " + std::to_string(config_.state_timeout_ms) +
                          " ms" + driveStates();
  latchSafetyStop(why);
  throw AxesError("axes: " + why);
}

std::string CanopenSlaveAxes::driveStates() const {
  return std::string(" (push_pull: ") + toString(master_.node(config_.push_pull.node_id).drive_state) +
         ", rotation: " + toString(master_.node(config_.rotation.node_id).drive_state) + ")";
}

void CanopenSlaveAxes::stop() {
  for (const AxisConfig* a : {&config_.push_pull, &config_.rotation}) {
    master_.setTargetVelocity(a->node_id, 0);
    master_.setHalt(a->node_id, true);
  }
  for (AxisRuntime& r : runtime_) r.commanded_velocity = 0.0;
  spdlog::info("axes: stop (zero velocity, halt)");
}

void CanopenSlaveAxes::quickStop() {
  enable_deadline_utime_ = 0;  // an enable under way is cancelled
  for (const AxisConfig* a : {&config_.push_pull, &config_.rotation}) {
    master_.setGoal(a->node_id, Goal::kQuickStop);
  }
  for (AxisRuntime& r : runtime_) r.commanded_velocity = 0.0;
  spdlog::warn("axes: quick stop");
}

void CanopenSlaveAxes::disable() {
  spdlog::info("axes: disable");
  enable_deadline_utime_ = 0;  // an enable under way is cancelled
  for (const AxisConfig* a : {&config_.push_pull, &config_.rotation}) {
    master_.setTargetVelocity(a->node_id, 0);
    master_.setGoal(a->node_id, Goal::kSwitchOnDisabled);
  }
  for (AxisRuntime& r : runtime_) r.commanded_velocity = 0.0;
  if (!brought_up_) return;
  // Wait for the drives to confirm (at exit this is the last thing the terminal does), but a
  // lost drive cannot confirm: say so rather than fail the shutdown.
  try {
    master_.waitUntil(
        [&] {
          const auto& p = master_.node(config_.push_pull.node_id);
          const auto& r = master_.node(config_.rotation.node_id);
          return (p.goal_reached || p.lost) && (r.goal_reached || r.lost);
        },
        milliseconds(config_.state_timeout_ms), "disable both drives");
  } catch (const canopen::Error& e) {
    spdlog::warn("axes: disable not confirmed: {}", e.what());
  }
}

CommandResult CanopenSlaveAxes::setVelocity(double push_pull_mm_s, double rotation_deg_s) {
  const int64_t now = master_.clock().monotonicUtime();
  const double dt_s =
      std::clamp((now - last_command_utime_) * 1e-6, 0.0, config_.max_command_interval_s);
  last_command_utime_ = now;

  CommandResult result;
  const double requested[2] = {push_pull_mm_s, rotation_deg_s};
  double sent[2] = {0.0, 0.0};
  for (AxisId id : {AxisId::kPushPull, AxisId::kRotation}) {
    const int i = static_cast<int>(id);
    const AxisConfig& a = config_.axis(id);
    const canopen::NodeStatus& n = master_.node(a.node_id);
    AxisRuntime& rt = runtime_[i];
    std::string reason;

    const double position = a.scale.toUnits(n.position_counts);
    LimitedVelocity lim = limitRate(a.limits, requested[i], rt.commanded_velocity, dt_s, position);
    if (lim.limited()) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s %s: asked %.3f, sent %.3f %s/s (at %.2f %s)",
                    toString(id), describeLimitFlags(lim.flags).c_str(), requested[i],
                    lim.velocity, unitOf(id), position, unitOf(id));
      reason = buf;
    }
    const bool following = safety_stop_reason_.empty() && !n.fault && !n.lost &&
                           n.goal == Goal::kOperationEnabled &&
                           n.drive_state == DriveState::kOperationEnabled;
    if (!following) {
      if (lim.velocity != 0.0 || requested[i] != 0.0) {
        reason = std::string(toString(id)) + " not enabled (" + toString(axisState(id).status) +
                 (safety_stop_reason_.empty() ? "" : ": " + safety_stop_reason_) + "): 0 sent";
      }
      lim.velocity = 0.0;
    }
    if (n.halt && lim.velocity != 0.0) master_.setHalt(a.node_id, false);
    int32_t counts = 0;
    try {
      counts = a.scale.toCounts(lim.velocity);
    } catch (const AxesError& e) {
      reason = e.what();
      lim.velocity = 0.0;
    }
    if (!master_.setTargetVelocity(a.node_id, counts) && reason.empty()) {
      reason = std::string(toString(id)) + ": not following, 0 sent";
    }
    sent[i] = lim.velocity;
    rt.commanded_velocity = lim.velocity;
    rt.limited = !reason.empty();
    if (!reason.empty()) {
      result.limited = true;
      result.limit_reason += (result.limit_reason.empty() ? "" : "; ") + reason;
    }
  }
  result.push_pull_mm_s = sent[0];
  result.rotation_deg_s = sent[1];
  return result;
}

void CanopenSlaveAxes::setClamp(bool closed) {
  const uint32_t bit = 1u << config_.clamp_output_bit;
  spdlog::info("axes: clamp {} (node {} 0x60FE bit {})", closed ? "close" : "open",
               config_.clamp_node_id, config_.clamp_output_bit);
  try {
    if (!clamp_mask_written_) {
      master_.sdoDownload(config_.clamp_node_id, canopen::od::kDigitalOutputs,
                          canopen::od::kDigitalOutputsMaskSub, bit, 4);
      clamp_mask_written_ = true;
    }
    master_.sdoDownload(config_.clamp_node_id, canopen::od::kDigitalOutputs,
                        canopen::od::kDigitalOutputsPhysicalSub, closed ? bit : 0u, 4);
  } catch (...) {
    rethrow(closed ? "close clamp" : "open clamp");
  }
  clamp_closed_ = closed;
}

void CanopenSlaveAxes::latchSafetyStop(const std::string& reason) {
  if (!safety_stop_reason_.empty()) return;
  safety_stop_reason_ = reason;
  spdlog::error("axes: safety stop: {}; quick stop of both axes", reason);
  quickStop();
}

void CanopenSlaveAxes::checkSafety() {
  if (master_.busFault()) {
    latchSafetyStop("bus fault: " + master_.busFaultText());
    return;
  }
  for (AxisId id : {AxisId::kPushPull, AxisId::kRotation}) {
    const canopen::NodeStatus& n = master_.node(config_.axis(id).node_id);
    if (n.lost) {
      latchSafetyStop(std::string(toString(id)) + " drive (node " + std::to_string(n.node) +
                      ") lost: " + n.lost_reason);
      return;
    }
    if (n.fault) {
      latchSafetyStop(std::string(toString(id)) + " drive (node " + std::to_string(n.node) +
                      ") fault: " + n.fault_text);
      return;
    }
  }
}

SlaveState CanopenSlaveAxes::poll() {
  master_.poll();
  if (brought_up_) checkSafety();
  followEnable();
  return state();
}

AxisState CanopenSlaveAxes::axisState(AxisId id) const {
  const AxisConfig& a = config_.axis(id);
  const canopen::NodeStatus& n = master_.node(a.node_id);
  AxisState s;
  if (n.lost) {
    s.status = AxisStatus::kLost;
    s.fault_text = n.lost_reason;
  } else if (n.fault) {
    s.status = AxisStatus::kFault;
    s.fault_code = n.fault_code;
    s.fault_text = n.fault_text;
  } else if (n.drive_state == DriveState::kQuickStopActive) {
    s.status = AxisStatus::kQuickStop;
  } else if (n.drive_state == DriveState::kOperationEnabled && n.goal == Goal::kOperationEnabled) {
    s.status = AxisStatus::kEnabled;
  } else {
    s.status = AxisStatus::kDisabled;
  }
  if (s.fault_text.empty() && !safety_stop_reason_.empty() && s.status != AxisStatus::kEnabled) {
    s.fault_text = "stopped: " + safety_stop_reason_;
  }
  s.position = a.scale.toUnits(n.position_counts);
  s.velocity = a.scale.toUnits(n.velocity_counts_s);
  s.commanded_velocity = runtime_[static_cast<int>(id)].commanded_velocity;
  s.limited = runtime_[static_cast<int>(id)].limited;
  s.update_utime = n.last_tpdo_utime;
  return s;
}

SlaveState CanopenSlaveAxes::state() const {
  SlaveState s;
  s.push_pull = axisState(AxisId::kPushPull);
  s.rotation = axisState(AxisId::kRotation);
  s.clamp_closed = clamp_closed_;
  s.bus_ok = !master_.busFault();
  s.bus_error = master_.busFaultText();
  return s;
}

void CanopenSlaveAxes::resetFaults() {
  spdlog::info("axes: reset faults ({})",
               safety_stop_reason_.empty() ? "none latched" : safety_stop_reason_);
  try {
    master_.resetBusFault();
    for (const AxisConfig* a : {&config_.push_pull, &config_.rotation}) {
      master_.resetFaults(a->node_id, milliseconds(config_.state_timeout_ms));
      if (brought_up_ && master_.node(a->node_id).nmt != canopen::NmtState::kOperational) {
        spdlog::info("axes: node {} is not operational (rebooted?): configuring it again",
                     a->node_id);
        master_.restartNode(a->node_id);
        if (a->node_id == config_.clamp_node_id) clamp_mask_written_ = false;
      }
    }
    master_.poll();
  } catch (...) {
    rethrow("reset faults");
  }
  safety_stop_reason_.clear();
  checkSafety();
  if (!safety_stop_reason_.empty()) {
    throw AxesError("axes: reset faults: the cause persists: " + safety_stop_reason_);
  }
}

}  // namespace endoservo::axes
