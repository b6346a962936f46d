#include <cstdio>

#include "bytes.hpp"

namespace endoservo::canopen::detail {

void failFrame(const can::Frame& f, uint8_t node, const char* what, const std::string& why) {
  throw FrameError(node, std::string(what) + ": frame " + can::toString(f) + ": " + why);
}

void expectFrame(const can::Frame& f, uint32_t id, int dlc, const char* what) {
  if (f.error) failFrame(f, 0, what, "is an error frame");
  if (f.extended) failFrame(f, 0, what, "has a 29-bit identifier");
  if (f.remote) failFrame(f, 0, what, "is a remote request");
  if (f.id != id) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "identifier is not 0x%03X", id);
    failFrame(f, 0, what, buf);
  }
  if (dlc >= 0 && f.dlc != dlc) {
    failFrame(f, static_cast<uint8_t>(id & 0x7F), what,
              "length " + std::to_string(f.dlc) + ", expected " + std::to_string(dlc));
  }
}

}  // namespace endoservo::canopen::detail
