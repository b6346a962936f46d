// The frame codec on headers and data the fuzzer chooses (raw with any stride, JPEG bytes of
// any shape): decodeFrame either returns pixels of the size the header says, read only from
// the message's own bytes, or throws InvalidMessage naming the problem. A raw frame that
// decodes is encoded again and must give the same rows.
#include <cstring>
#include <stdexcept>

#include "endoservo/messaging/error.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace msg = endoservo::messaging;
  endoservo::fuzz::Input in(data, size);
  endoservo_lcm::frame_t f{};
  f.utime = 1;
  f.sequence = 1;
  f.source = "fuzz";
  // Small sizes, so the fuzzer can make consistent headers; any value still reaches the checks.
  f.width = in.takeBool() ? in.take<int32_t>() : in.take<uint8_t>();
  f.height = in.takeBool() ? in.take<int32_t>() : in.take<uint8_t>();
  f.stride = in.takeBool() ? in.take<int32_t>() : in.take<uint16_t>();
  f.format = in.take<int8_t>() % 4;
  f.encoding = in.take<int8_t>() % 3;
  f.data = in.rest();
  f.num_data_bytes = static_cast<int32_t>(f.data.size());
  try {
    const msg::DecodedFrame d = msg::decodeFrame(f);
    if (d.width() != f.width || d.height() != f.height) throw std::logic_error("decoded size differs");
    if (f.encoding == endoservo_lcm::frame_t::ENCODING_RAW) {
      endoservo_lcm::frame_t again{};
      msg::encodeFrame(d.view(), f.utime, f.sequence, f.source, msg::FrameEncodeOptions{}, again);
      const size_t row = again.stride;
      for (int y = 0; y < f.height; ++y)
        if (std::memcmp(again.data.data() + y * row, f.data.data() + static_cast<size_t>(y) * f.stride, row) != 0)
          throw std::logic_error("raw frame does not survive decode + encode");
    }
  } catch (const msg::InvalidMessage&) {
  }
  return 0;
}
