# harness: the simulated world the terminal is tested against, in one place: the simulator
# (libs/sim: phantom, wire, force model, renderer), the slave's virtual CiA 402 drives on a CAN
# bus (libs/vdrive), the scripted operator, the one multi-rate scheduler (physics, frames,
# force, master) and the closed-loop run (the main job). It serves endoservo-sim,
# endoservo-servo --sim, the end-to-end tests and the benchmarks. What runs on the terminal
# (libs/control) never links it.
add_library(endoservo_harness
  src/simulated_slave.cpp
  src/axis_state_follower.cpp
  src/tip_truth_message.cpp
  src/virtual_slave.cpp
  src/world_scheduler.cpp
  src/closed_loop_run.cpp
  src/main_job.cpp
  src/run_plots.cpp
  src/guided_operator.cpp
  src/teleop_trial.cpp
  src/phase_times.cpp)
add_library(endoservo::harness ALIAS endoservo_harness)
target_include_directories(endoservo_harness PUBLIC include)
target_link_libraries(endoservo_harness
  PUBLIC endoservo::control endoservo::sim endoservo::vdrive endoservo::axes endoservo::can endoservo::lcm_convert
         endoservo::messaging endoservo::lcm_types endoservo::opencv endoservo::core
  PRIVATE endoservo::evaluation endoservo::warnings)
