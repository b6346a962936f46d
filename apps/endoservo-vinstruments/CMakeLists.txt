# endoservo-vinstruments: the virtual CiA 401 I/O module and CiA 404 load-cell amplifier
# (libs/vdrive) on a SocketCAN interface, for the bench and the real-bus tests.
add_executable(endoservo-vinstruments main.cpp)
target_link_libraries(endoservo-vinstruments PRIVATE
  endoservo::vdrive endoservo::can endoservo::core CLI11::CLI11 endoservo::warnings)
