#include "endoservo/loadcell/loadcell.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::loadcell {

using R = endoservo_lcm::force_reading_t;

LoadCellConfig LoadCellConfig::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"bus", "node_id", "source", "channel", "newtons_per_count", "sign", "range_n", "tare_at_start",
                   "tpdo_period_ms", "silence_timeout_ms", "sdo_timeout_ms"});
  LoadCellConfig c;
  c.bus_interface = s.get<std::string>("bus");
  c.node = static_cast<canopen::NodeId>(s.getIntInRange("node_id", 1, 127));
  const std::string src = s.get<std::string>("source");
  if (src == "cia404") c.source = Source::kCia404;
  else if (src == "cia401") c.source = Source::kCia401;
  else s.fail("source", "must be cia404 or cia401, not '" + src + "'");
  c.channel = s.getIntInRange("channel", 1, canopen::cia401::kMaxChannels);
  c.newtons_per_count = s.getInRange("newtons_per_count", 1e-9, 1.0);
  const double sign = s.get<double>("sign");
  if (sign != 1.0 && sign != -1.0) s.fail("sign", "must be 1 or -1");
  c.sign = sign;
  c.range_n = s.getInRange("range_n", 0.01, 1000.0);
  c.tare_at_start = s.get<bool>("tare_at_start");
  // The robot needs 500 Hz or more (1 or 2 ms); up to 10 ms for an emulated test machine.
  c.tpdo_period_ms = s.getIntInRange("tpdo_period_ms", 1, 10);
  c.silence_timeout_us = std::llround(s.getInRange("silence_timeout_ms", 2.0, 1000.0) * 1000.0);
  if (c.silence_timeout_us <= int64_t{c.tpdo_period_ms} * 1000)
    s.fail("silence_timeout_ms", "must exceed tpdo_period_ms");
  c.sdo_timeout_ms = s.getIntInRange("sdo_timeout_ms", 1, 10000);
  return c;
}

Sample fromProcessValue(const canopen::cia404::ProcessValue& pv, const LoadCellConfig& c) {
  using namespace canopen::cia404;
  Sample s;
  s.force_n = c.sign * pv.value * c.newtons_per_count;
  if (pv.status & kStatusNotValid) s.status = R::STATUS_FAULT;
  else if (pv.status & (kStatusPositiveOverload | kStatusNegativeOverload)) s.status = R::STATUS_OVERRANGE;
  else if (std::fabs(s.force_n) > c.range_n) s.status = R::STATUS_OVERRANGE;
  if (s.status == R::STATUS_OVERRANGE) s.force_n = std::clamp(s.force_n, -c.range_n, c.range_n);
  return s;
}

Sample fromAnalogueInput(int16_t raw, double zero_counts, const LoadCellConfig& c) {
  Sample s;
  s.force_n = c.sign * (raw - zero_counts) * c.newtons_per_count;
  if (raw == INT16_MAX || raw == INT16_MIN || std::fabs(s.force_n) > c.range_n) {
    s.status = R::STATUS_OVERRANGE;
    s.force_n = std::clamp(s.force_n, -c.range_n, c.range_n);
  }
  return s;
}

std::optional<Sample> SilenceWatch::silentAt(int64_t now_us) const {
  if (heard_ && now_us - last_us_ <= limit_us_) return std::nullopt;
  Sample s = last_;
  s.status = R::STATUS_DISCONNECTED;
  return s;
}

std::vector<canopen::SdoWrite> setupWrites(const LoadCellConfig& c) {
  if (c.source == Source::kCia404) return {{0x1800, 5, static_cast<uint32_t>(c.tpdo_period_ms), 2}};
  return {};
}

std::optional<canopen::SdoWrite> tareWrite(const LoadCellConfig& c) {
  if (c.source != Source::kCia404) return std::nullopt;
  return canopen::SdoWrite{canopen::cia404::kAutozero, 1, canopen::cia404::kAutozeroSignature, 4};
}

}  // namespace endoservo::loadcell
