# tracking: the scale-adaptive mean-shift (ASMS) tip tracker of the paper's section III, on
# non-owning views of grey and colour frames (cv::Mat, vpImage), reading only the search region.
add_library(endoservo_tracking
  src/types.cpp
  src/image_view.cpp
  src/params.cpp
  src/asms_core.cpp
  src/mean_shift.cpp
  src/scan_order.cpp
  src/histogram_locator.cpp
  src/marker_locator.cpp
  src/wire_tip_locator.cpp
  src/asms_tracker.cpp
  src/marker.cpp
  src/wire_tip.cpp
  src/wire_trace.cpp)
add_library(endoservo::tracking ALIAS endoservo_tracking)
target_include_directories(endoservo_tracking PUBLIC include)
target_link_libraries(endoservo_tracking
  PUBLIC endoservo::core endoservo::opencv endoservo::visp
  PRIVATE endoservo::warnings)
# The inner loops are per-pixel arithmetic on the search region: -O3 lets the compiler
# vectorise them even when the build type is RelWithDebInfo or Debug's flags are in use.
target_compile_options(endoservo_tracking PRIVATE -O3)
