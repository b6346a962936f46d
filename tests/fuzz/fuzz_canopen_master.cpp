// The master's side of CANopen: every decoder the master runs on what drives send (SDO
// responses, TPDO1/TPDO2, EMCY, heartbeats and boot-ups, NMT, COB-ID classes), then the same
// frames, error frames among them, through a canopen::Master on an in-process bus (its poll
// reads and handles them). Wrong frames throw canopen::Error from the decoders and never crash
// or wedge the master.
#include <functional>

#include "endoservo/can/error.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/emcy.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/master.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/core/log.hpp"
#include "fuzz_input.hpp"

namespace {
namespace can = endoservo::can;
namespace co = endoservo::canopen;

template <typename F>
void decode(F f) {
  try {
    f();
  } catch (const co::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool quiet = [] {
    spdlog::set_level(spdlog::level::off);  // the master logs every fault it sees
    return true;
  }();
  (void)quiet;
  endoservo::fuzz::Input in(data, size);
  std::vector<can::Frame> frames;
  while (!in.empty() && frames.size() < 64) {
    can::Frame f = in.takeFrame();
    // A few error frames (bus-off, controller, protocol classes) among them.
    if ((f.id & 0x700) == 0x700 && f.dlc == 8 && f.data[7] == 0xEE) {
      f.error = true;
      f.id = f.data[0] & 0x7F;
    }
    frames.push_back(f);
  }
  // Each frame through the decoder its COB-ID names, and through one other chosen by its
  // first data byte (refusing a frame of the wrong kind is a path too). Not every decoder on
  // every frame: each refusal is an exception, and under ASan an exception costs a system call
  // (the stack unpoisoning of __asan_handle_no_return); six per frame made the target run a
  // few hundred inputs a second.
  using FC = co::FunctionCode;
  const std::function<void(const can::Frame&)> decoders[] = {
      [](const can::Frame& f) { (void)co::decodeSdoResponse(f); },
      [](const can::Frame& f) { (void)co::decodeTpdo1(f); },
      [](const can::Frame& f) { (void)co::decodeTpdo2(f); },
      [](const can::Frame& f) { (void)co::emcyCodeName(co::decodeEmcy(f).error_code); },
      [](const can::Frame& f) { (void)co::decodeHeartbeat(f); },
      [](const can::Frame& f) { (void)co::decodeNmt(f); },
  };
  auto decoderFor = [](FC fc) -> int {
    switch (fc) {
      case FC::kSdoResponse: return 0;
      case FC::kTpdo1: return 1;
      case FC::kTpdo2: return 2;
      case FC::kEmcy: return 3;
      case FC::kHeartbeat: return 4;
      case FC::kNmt: return 5;
      default: return -1;
    }
  };
  for (const can::Frame& f : frames) {
    const int own = decoderFor(co::classifyCobId(f.id, f.extended).function);
    if (own >= 0) decode([&] { decoders[own](f); });
    const int other = (f.dlc > 0 ? f.data[0] : f.id) % 6;
    if (other != own) decode([&] { decoders[other](f); });
    if (f.dlc >= 8) (void)co::sdoAbortName(uint32_t{f.data[4]} | uint32_t{f.data[5]} << 8 |
                                           uint32_t{f.data[6]} << 16 | uint32_t{f.data[7]} << 24);
  }
  can::InProcessBus bus("fuzz");
  auto drives = bus.connect("drives");
  auto terminal = bus.connect("master");
  // The shortest waits the master accepts: nothing answers its SDOs here, and a fuzzer that
  // waits 200 ms per input learns nothing.
  co::MasterParams params;
  params.sdo_timeout_ms = 1;
  params.boot_timeout_ms = 1;
  params.send_timeout_ms = 0;
  co::Master master(*terminal, params, {1, 2});
  for (const can::Frame& f : frames) {
    try {
      if (f.error) bus.inject(f);
      else drives->send(f, std::chrono::microseconds(0));
    } catch (const can::Error&) {
      break;  // queue full: enough for this input
    }
  }
  try {
    master.poll();
    master.setGoal(1, co::cia402::Goal::kOperationEnabled);
    (void)master.setTargetVelocity(1, 1000);
    master.poll();
  } catch (const endoservo::core::Error&) {
    // a send into a full queue, a latched bus fault: named errors
  }
  return 0;
}
