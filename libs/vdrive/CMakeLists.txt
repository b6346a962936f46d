# vdrive: a simulated CiA 402 stepper drive on a can::Bus (SocketCAN or in-process): NMT, SDO
# server, PDOs, heartbeat producer/consumer, EMCY, the power state machine, a velocity ramp
# integrated into position, and fault injection. Used by the real-bus tests, the
# endoservo-vdrive app and the closed-loop simulator.
add_library(endoservo_vdrive
  src/motion.cpp
  src/drive_state_machine.cpp
  src/object_dictionary.cpp
  src/virtual_drive.cpp
  src/drive_runner.cpp
  src/fault_schedule.cpp
  src/virtual_node.cpp
  src/sdo_server.cpp)
add_library(endoservo::vdrive ALIAS endoservo_vdrive)
target_include_directories(endoservo_vdrive PUBLIC include)
target_link_libraries(endoservo_vdrive
  PUBLIC endoservo::canopen endoservo::can endoservo::core Threads::Threads
  PRIVATE endoservo::warnings)
