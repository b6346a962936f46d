# canopen: the CANopen (CiA 301) master and CiA 402 drive profile for the slave's drives. The
# protocol (frame build/parse, state machines) is pure code; the master drives a can::Bus.
add_library(endoservo_canopen
  src/error.cpp
  src/format.cpp
  src/frame_check.cpp
  src/cob_id.cpp
  src/nmt.cpp
  src/sdo.cpp
  src/pdo.cpp
  src/emcy.cpp
  src/cia402.cpp
  src/master.cpp
  src/io_profiles.cpp
  src/sdo_client.cpp)
add_library(endoservo::canopen ALIAS endoservo_canopen)
target_include_directories(endoservo_canopen PUBLIC include)
target_link_libraries(endoservo_canopen
  PUBLIC endoservo::can endoservo::core
  PRIVATE endoservo::warnings)
