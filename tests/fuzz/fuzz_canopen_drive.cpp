// The drive's side of CANopen: the SDO-server and RPDO decoders on what a master sends, then
// the frames through a powered-on vdrive::VirtualDrive (NMT, SDO reads and writes of any
// object with any value, RPDOs, heartbeats, SYNC) with time advancing between them. The drive
// must answer with aborts and EMCYs, never crash, and keep its state machine consistent.
#include "endoservo/can/error.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace can = endoservo::can;
  namespace co = endoservo::canopen;
  static const bool quiet = [] {
    spdlog::set_level(spdlog::level::off);
    return true;
  }();
  (void)quiet;
  endoservo::fuzz::Input in(data, size);
  can::InProcessBus bus("fuzz");
  auto endpoint = bus.connect("drive");
  auto master = bus.connect("master");
  endoservo::vdrive::DriveConfig config;
  config.node_id = 1;
  endoservo::vdrive::VirtualDrive drive(*endpoint, config);
  int64_t now = 1'000'000;
  drive.powerOn(now);
  for (int n = 0; !in.empty() && n < 64; ++n) {
    const can::Frame f = in.takeFrame();
    // The decoder the COB-ID names, and the other one on every 8th frame (a refusal is an
    // exception, which under ASan costs a system call: both on every frame halved the rate).
    const co::FunctionCode fc = co::classifyCobId(f.id, f.extended).function;
    const bool both = (n % 8) == 0;
    if (fc == co::FunctionCode::kSdoRequest || both) {
      try {
        (void)co::decodeSdoRequest(f);
      } catch (const co::Error&) {
      }
    }
    if (fc == co::FunctionCode::kRpdo1 || both) {
      try {
        (void)co::decodeRpdo1(f);
      } catch (const co::Error&) {
      }
    }
    now += in.take<uint8_t>() * 1000;  // up to 255 ms between frames: heartbeats may time out
    try {
      drive.handleFrame(f, now);
      drive.advance(now);
      drive.poll(now);
    } catch (const can::Error&) {
      // the drive's transmit queue is full (nobody reads it here): drain and go on
    }
    while (master->receive(std::chrono::microseconds(0))) {
    }
    (void)drive.status();
  }
  return 0;
}
