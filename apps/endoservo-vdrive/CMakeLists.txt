# endoservo-vdrive: one or more virtual CiA 402 drives on a SocketCAN interface (vcan0 on a
# bench or in the test guest), with faults injected on a timetable; every state change logged.
add_executable(endoservo-vdrive main.cpp)
target_link_libraries(endoservo-vdrive PRIVATE
  endoservo::vdrive endoservo::can endoservo::core CLI11::CLI11 endoservo::warnings)
