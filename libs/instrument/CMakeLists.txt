# instrument: what the terminal's CANopen instrument processes (endoservo-brake,
# endoservo-loadcell) share: their command line (--config, --messaging-config, --set, --bus,
# --log-level), their configuration loaded with the overrides, a SocketCAN bus that receives
# only their node's frames, the stop signals and the error exit.
add_library(endoservo_instrument src/instrument_app.cpp)
add_library(endoservo::instrument ALIAS endoservo_instrument)
target_include_directories(endoservo_instrument PUBLIC include)
target_link_libraries(endoservo_instrument
  PUBLIC endoservo::messaging endoservo::can endoservo::core CLI11::CLI11
  PRIVATE endoservo::warnings)
