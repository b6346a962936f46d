# endoservo-track: the tracker offline on a sequence folder, a folder of sequences, a video
# file or a generated sequence; boxes, OTB metrics, precision/success plots, optional display.
add_executable(endoservo-track main.cpp frame_display.cpp)
find_package(X11 REQUIRED)
target_link_libraries(endoservo-track PRIVATE
  endoservo::evaluation endoservo::tracking endoservo::core endoservo::visp X11::X11
  CLI11::CLI11 spdlog::spdlog endoservo::warnings)
