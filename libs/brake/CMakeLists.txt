# brake: the master's MR-fluid brake driven through a CiA 401 analogue output: level -> output
# map, the watchdog on the terminal's force_feedback messages, the module's setup (pure).
add_library(endoservo_brake src/brake.cpp)
add_library(endoservo::brake ALIAS endoservo_brake)
target_include_directories(endoservo_brake PUBLIC include)
target_link_libraries(endoservo_brake
  PUBLIC endoservo::canopen endoservo::lcm_types endoservo::core
  PRIVATE endoservo::warnings)
