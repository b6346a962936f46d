# endoservo-loadcell: the slave's load cell, CANopen amplifier (SocketCAN) -> force_reading_t (LCM).
add_executable(endoservo-loadcell main.cpp)
target_link_libraries(endoservo-loadcell PRIVATE
  endoservo::loadcell endoservo::canopen endoservo::can endoservo::messaging endoservo::instrument endoservo::core CLI11::CLI11
  endoservo::warnings)
