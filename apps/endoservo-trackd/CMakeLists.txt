# endoservo-trackd: the tracker as an LCM service. The service itself is a small library so the
# tests (tests/messaging) drive it in-process over memq:// and file://.
add_library(endoservo_trackd_service STATIC tracker_service.cpp)
target_include_directories(endoservo_trackd_service PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(endoservo_trackd_service
  PUBLIC endoservo::messaging endoservo::tracking endoservo::lcm_convert
  PRIVATE endoservo::warnings)

add_executable(endoservo-trackd main.cpp)
target_link_libraries(endoservo-trackd PRIVATE
  endoservo_trackd_service endoservo::evaluation endoservo::core CLI11::CLI11 endoservo::warnings)
