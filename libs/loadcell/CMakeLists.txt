# loadcell: the slave's load cell behind a CANopen amplifier (CiA 404 process value on TPDO1,
# or a CiA 401 analogue input on TPDO2): scaling, status (ok / overrange / fault / silent), the
# setup and tare writes (pure).
add_library(endoservo_loadcell src/loadcell.cpp)
add_library(endoservo::loadcell ALIAS endoservo_loadcell)
target_include_directories(endoservo_loadcell PUBLIC include)
target_link_libraries(endoservo_loadcell
  PUBLIC endoservo::canopen endoservo::lcm_types endoservo::core
  PRIVATE endoservo::warnings)
