# endoservo-master: the master console process. Reads the motion sensor and the foot switch
# through evdev (libs/master), publishes master_command_t at a fixed rate on LCM.
add_executable(endoservo-master main.cpp)
target_link_libraries(endoservo-master PRIVATE
  endoservo::master endoservo::messaging endoservo::core CLI11::CLI11 endoservo::warnings)
