# endoservo-sim: the simulated slave side in real time: phantom, wire, load cell and frames
# published over LCM, the virtual drives on a SocketCAN interface, scripted master commands.
add_executable(endoservo-sim main.cpp)
target_link_libraries(endoservo-sim PRIVATE
  endoservo::harness endoservo::master endoservo::messaging endoservo::lcm_convert endoservo::axes endoservo::can endoservo::core
  CLI11::CLI11 endoservo::warnings)
