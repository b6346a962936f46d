#pragma once
// The slave's load cell: a strain-gauge cell behind a CANopen amplifier on the terminal's CAN
// bus. Two ways to read it (config `source:`):
//   - cia404: a CiA 404 measuring amplifier, process value 0x9130 sub 1 (INTEGER32) and status
//     0x6150 sub 1 in TPDO1; tare by its autozero (0x6125 sub 1 = "zero");
//   - cia401: an analogue input (0x6401 sub channel, INTEGER16) of a generic I/O module, TPDO2;
//     the zero is then the terminal's: the tare averages the inputs.
// Pure parts here: counts -> newtons, the status of each sample, silence (no sample within the
// limit is STATUS_DISCONNECTED, never a zero force), the setup writes.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/lcm_types.hpp"

namespace endoservo::loadcell {

enum class Source { kCia404, kCia401 };

/// Section `loadcell:` of config/loadcell.yaml.
struct LoadCellConfig {
  std::string bus_interface;
  canopen::NodeId node = 0;
  Source source = Source::kCia404;
  int channel = 1;                  ///< cia401: analogue input 1..4
  double newtons_per_count = 0.001;
  double sign = 1.0;                ///< +1 / -1: compression (the wire resisting) is +
  double range_n = 5.0;             ///< the cell's measuring range; beyond it: overrange
  bool tare_at_start = true;
  int tpdo_period_ms = 1;           ///< 0x1800 sub 5 (cia404): the amplifier's sample period
  int64_t silence_timeout_us = 0;   ///< named limit: no sample this long -> disconnected
  int sdo_timeout_ms = 200;

  static LoadCellConfig fromConfig(const core::ConfigNode& section);
};

/// One sample as the terminal publishes it.
struct Sample {
  double force_n = 0.0;
  int8_t status = endoservo_lcm::force_reading_t::STATUS_OK;
};

/// CiA 404: counts and status bits -> newtons and status.
Sample fromProcessValue(const canopen::cia404::ProcessValue& pv, const LoadCellConfig& c);
/// CiA 401: a raw input (ADC counts) minus the terminal's zero -> newtons; an input at the
/// INTEGER16 limits is a saturated ADC: overrange.
Sample fromAnalogueInput(int16_t raw, double zero_counts, const LoadCellConfig& c);

/// Keeps the last sample and says when the amplifier has gone silent.
class SilenceWatch {
 public:
  explicit SilenceWatch(int64_t limit_us) : limit_us_(limit_us) {}
  void onSample(const Sample& s, int64_t now_us) {
    last_ = s;
    last_us_ = now_us;
    heard_ = true;
  }
  /// The reading to publish for a silent amplifier (STATUS_DISCONNECTED with the last force it
  /// measured), or nullopt while samples come.
  std::optional<Sample> silentAt(int64_t now_us) const;

 private:
  int64_t limit_us_;
  Sample last_;
  int64_t last_us_ = 0;
  bool heard_ = false;
};

/// SDO writes before NMT start (cia404: the TPDO1 period).
std::vector<canopen::SdoWrite> setupWrites(const LoadCellConfig& c);
/// The tare write (cia404: autozero); nullopt for cia401 (the terminal averages instead).
std::optional<canopen::SdoWrite> tareWrite(const LoadCellConfig& c);

}  // namespace endoservo::loadcell
