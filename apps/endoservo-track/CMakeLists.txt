# endoservo-track: the tracker offline on a sequence folder, a folder of sequences, a video
# file or a generated sequence; boxes, OTB metrics, precision/success plots, optional display.
add_executable(endoservo-track main.cpp frame_display.cpp)
find_package(X11 REQUIRED)
target_link_libraries(endoservo-track PRIVATE
  endoservo::evaluation endoservo::tracking endoservo::core endoservo::visp X11::X11
  CLI11::CLI11 spdlog::spdlog endoservo::warnings)
# ViSP's exported link line names every ViSP module and its dependencies (about 260 shared
# libraries); load only those the tool uses, so each start (tests run it a dozen times) is quick.
target_link_options(endoservo-track PRIVATE -Wl,--as-needed)
