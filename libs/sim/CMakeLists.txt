# sim: the simulated slave side for running the closed loop without a robot, an X-ray or a
# patient: vessel phantom, wire, load cell, frame renderer, scripted master commands, and the
# virtual CiA 402 drives (libs/vdrive) hosted on a can::Bus. Pure and seeded: no LCM inside.
add_library(endoservo_sim
  src/geometry.cpp
  src/phantom.cpp
  src/wire.cpp
  src/force_model.cpp
  src/renderer.cpp
  src/simulator.cpp
  src/master_script.cpp
  src/simulated_slave.cpp)
add_library(endoservo::sim ALIAS endoservo_sim)
target_include_directories(endoservo_sim PUBLIC include)
target_link_libraries(endoservo_sim
  PUBLIC endoservo::core endoservo::opencv Eigen3::Eigen endoservo::vdrive endoservo::axes endoservo::supervisor
         endoservo::can
  PRIVATE endoservo::warnings)

# The simulator's truth as LCM messages (endoservo-sim and the closed-loop run publish it).
add_library(endoservo_sim_messages src/tip_truth_message.cpp)
add_library(endoservo::sim_messages ALIAS endoservo_sim_messages)
target_link_libraries(endoservo_sim_messages
  PUBLIC endoservo::sim endoservo::lcm_types
  PRIVATE endoservo::warnings)
