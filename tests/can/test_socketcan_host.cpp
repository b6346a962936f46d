// SocketCanBus on the machine running the tests. The development and CI kernels have no CAN:
// there the bus must fail with CanUnsupportedError naming the problem and the way out. On a
// kernel with CAN (a control terminal, or the vcan guest) the same test checks the other
// documented outcomes instead.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cerrno>

#include "endoservo/can/socketcan_bus.hpp"

namespace can = endoservo::can;

namespace {
bool kernelHasCan() {
  struct stat info;
  return ::stat("/proc/net/can", &info) == 0;  // created by the can module
}
}  // namespace

TEST(SocketCanHost, ReportsAKernelWithoutCanClearly) {
  if (kernelHasCan()) {
    // A CAN kernel: an unknown interface is a NoSuchInterfaceError, never the "no CAN" error.
    EXPECT_THROW(can::SocketCanBus("nosuchcan9"), can::NoSuchInterfaceError);
    return;
  }
  try {
    can::SocketCanBus bus("vcan0");
    FAIL() << "opened a CAN socket on a kernel without /proc/net/can";
  } catch (const can::CanUnsupportedError& e) {
    EXPECT_TRUE(e.errnoValue() == EAFNOSUPPORT || e.errnoValue() == EPROTONOSUPPORT)
        << e.errnoValue();
    EXPECT_EQ(e.interfaceName(), "vcan0");
    const std::string message = e.what();
    EXPECT_NE(message.find("vcan0"), std::string::npos) << message;
    EXPECT_NE(message.find("no SocketCAN"), std::string::npos) << message;
    EXPECT_NE(message.find("scripts/vcan-guest.sh"), std::string::npos) << message;
    EXPECT_NE(message.find("errno"), std::string::npos) << message;
  }
  // It is also a SocketError and a can::Error, for callers that catch the broader types.
  EXPECT_THROW(can::SocketCanBus("vcan0"), can::SocketError);
  EXPECT_THROW(can::SocketCanBus("vcan0"), can::Error);
}

TEST(SocketCanHost, RejectsImpossibleInterfaceNamesBeforeAnySocket) {
  EXPECT_THROW(can::SocketCanBus(""), can::NoSuchInterfaceError);
  EXPECT_THROW(can::SocketCanBus("a-name-longer-than-ifnamsiz"), can::NoSuchInterfaceError);
}
