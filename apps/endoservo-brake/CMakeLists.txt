# endoservo-brake: the master's MR brake, force_feedback_t (LCM) -> CiA 401 analogue output
# (SocketCAN), with a watchdog to the safe level.
add_executable(endoservo-brake main.cpp)
target_link_libraries(endoservo-brake PRIVATE
  endoservo::brake endoservo::canopen endoservo::can endoservo::messaging endoservo::instrument endoservo::core CLI11::CLI11
  endoservo::warnings)
