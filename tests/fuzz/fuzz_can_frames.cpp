// CAN frames as the kernel hands them over (struct can_frame, any flags, any length byte),
// error frames decoded into their classes and controller states, and the text forms: candump
// frames and receive-filter lists as an operator types them. Bad text throws can::Error.
#include <linux/can.h>

#include <cstring>
#include <stdexcept>

#include "endoservo/can/error.hpp"
#include "endoservo/can/error_frame.hpp"
#include "endoservo/can/filter.hpp"
#include "endoservo/can/kernel_frame.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace can = endoservo::can;
  endoservo::fuzz::Input in(data, size);
  struct can_frame k {};
  const std::vector<uint8_t> raw = in.takeBytes(sizeof k);
  if (!raw.empty()) std::memcpy(&k, raw.data(), raw.size());
  try {
    const can::Frame f = can::fromKernelFrame(k, 0);
    if (f.dlc > can::kMaxDataBytes) throw std::logic_error("frame longer than 8 bytes accepted");
    (void)can::toString(f);
    if (f.error) {
      (void)can::toString(can::decodeErrorFrame(f));
    } else {
      can::validate(f);
      const struct can_frame back = can::toKernelFrame(f);
      if (!can::sameContent(can::fromKernelFrame(back, 0), f)) throw std::logic_error("kernel frame round trip");
      if (!f.remote && !can::sameContent(can::parseFrame(can::toString(f)), f))
        throw std::logic_error("text round trip");
    }
  } catch (const can::Error&) {
  }
  const std::string text = endoservo::fuzz::asText(data, size);
  try {
    (void)can::parseFrame(text);
  } catch (const can::Error&) {
  }
  try {
    const can::FilterSet set = can::parseFilterList(text);
    (void)set;
  } catch (const can::Error&) {
  }
  return 0;
}
