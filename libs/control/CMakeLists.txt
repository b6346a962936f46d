# control: the control terminal's loop, tracker -> visual servo -> safety supervisor -> slave
# axes, with LCM in and out (ControlLoop), and the closed-loop run against the in-process
# simulator (ClosedLoopRun, the main job), plus the simulated-time axes (KinematicSlaveAxes) and
# CANopen on virtual drives (VirtualSlave). endoservo-servo, the end-to-end tests and the
# servo benchmark all run this code.
add_library(endoservo_control
  src/control_loop.cpp
  src/kinematic_axes.cpp
  src/closed_loop_run.cpp)
add_library(endoservo::control ALIAS endoservo_control)
target_include_directories(endoservo_control PUBLIC include)
target_link_libraries(endoservo_control
  PUBLIC endoservo::servo endoservo::supervisor endoservo::tracking endoservo::axes endoservo::lcm_convert
         endoservo::vdrive endoservo::can endoservo::sim endoservo::sim_messages endoservo::messaging
         endoservo::lcm_types endoservo::opencv endoservo::core
  PRIVATE endoservo::warnings)
