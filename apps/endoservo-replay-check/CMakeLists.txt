# endoservo-replay-check: regression check of the tracker against a recorded log.
add_executable(endoservo-replay-check main.cpp)
target_link_libraries(endoservo-replay-check PRIVATE
  endoservo_trackd_service endoservo::evaluation endoservo::core CLI11::CLI11 endoservo::warnings)
