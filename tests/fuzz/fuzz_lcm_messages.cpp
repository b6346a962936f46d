// Every LCM type through the receive path of messaging::Bus (wire check against the bytes,
// lcm-gen decode, content validation), then through the conversions to domain types: a
// message the validator accepted must convert without an error (the two agree), and a frame
// it accepted must decode or be refused with InvalidMessage. First byte: which type.
#include <stdexcept>

#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/error.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "fuzz_input.hpp"

namespace {
namespace lc = endoservo::lcm_convert;
namespace msg = endoservo::messaging;
namespace t = endoservo_lcm;

template <typename T>
void receive(const std::vector<uint8_t>& bytes, void (*use)(const T&)) {
  msg::detail::TypedSubscription<T> sub("FUZZ", [use](const T& m, const msg::ReceiveInfo&) { use(m); });
  static const std::string channel = "FUZZ";
  (void)sub.dispatch(bytes.data(), bytes.size(), msg::ReceiveInfo{channel, 0, bytes.size()});
}

void useFrame(const t::frame_t& m) {
  try {
    const msg::DecodedFrame d = msg::decodeFrame(m);
    if (d.width() != m.width || d.height() != m.height) throw std::logic_error("decoded size differs");
  } catch (const msg::InvalidMessage&) {
    // a JPEG that does not decode: refused by name
  }
}
void useRoadmap(const t::roadmap_t& m) { useFrame(m.frame); }
void useMaster(const t::master_command_t& m) { (void)lc::modeRequestFromLcm(m.mode_request); }
void useTrack(const t::tip_track_t& m) { (void)lc::trackResultFromLcm(m); }
void useInit(const t::tracker_init_t& m) { (void)lc::boxFromLcm(m); }
void useAxisState(const t::axis_state_t& m) { (void)lc::slaveStateFromLcm(m); }
void useStatus(const t::servo_status_t& m) {
  (void)lc::stateFromLcm(m.state);
  (void)lc::stateFromLcm(m.previous_state);
  (void)lc::reasonFromLcm(m.reason_code);
}
template <typename T>
void ignore(const T&) {}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  endoservo::fuzz::Input in(data, size);
  const uint8_t which = in.take<uint8_t>();
  const std::vector<uint8_t> bytes = in.rest();
  switch (which % 12) {
    case 0: receive<t::frame_t>(bytes, useFrame); break;
    case 1: receive<t::master_command_t>(bytes, useMaster); break;
    case 2: receive<t::force_reading_t>(bytes, ignore<t::force_reading_t>); break;
    case 3: receive<t::tip_track_t>(bytes, useTrack); break;
    case 4: receive<t::target_t>(bytes, ignore<t::target_t>); break;
    case 5: receive<t::tracker_init_t>(bytes, useInit); break;
    case 6: receive<t::axis_command_t>(bytes, ignore<t::axis_command_t>); break;
    case 7: receive<t::axis_state_t>(bytes, useAxisState); break;
    case 8: receive<t::servo_status_t>(bytes, useStatus); break;
    case 9: receive<t::force_feedback_t>(bytes, ignore<t::force_feedback_t>); break;
    case 10: receive<t::tip_truth_t>(bytes, ignore<t::tip_truth_t>); break;
    case 11: receive<t::roadmap_t>(bytes, useRoadmap); break;
  }
  return 0;
}
