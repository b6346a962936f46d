# axes: the slave's two axes (push-pull, rotation) and its clamp in physical units. SlaveAxes is
# the interface the safety supervisor commands; CanopenSlaveAxes implements it on two CiA 402
# drives through libs/canopen. Unit conversion and rate limiting are pure code.
add_library(endoservo_axes
  src/slave_axes.cpp
  src/units.cpp
  src/rate_limit.cpp
  src/axes_config.cpp
  src/canopen_slave_axes.cpp)
add_library(endoservo::axes ALIAS endoservo_axes)
target_include_directories(endoservo_axes PUBLIC include)
target_link_libraries(endoservo_axes
  PUBLIC endoservo::canopen endoservo::can endoservo::core
  PRIVATE endoservo::warnings)
