# endoservo-axes: bring-up tool for the slave's drives and clamp on SocketCAN (list, enable,
# jog, clamp, state).
add_executable(endoservo-axes main.cpp)
target_link_libraries(endoservo-axes PRIVATE
  endoservo::axes endoservo::canopen endoservo::can endoservo::core CLI11::CLI11
  spdlog::spdlog endoservo::warnings)
