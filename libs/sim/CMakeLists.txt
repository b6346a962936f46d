# sim: the physics and pictures of the simulated slave side, for running the closed loop
# without a robot, an X-ray or a patient: vessel phantom, wire, load cell, frame renderer,
# scripted master commands. Pure and seeded: no LCM, no CAN inside (the drives, the scheduler
# and the messages of the simulated world are libs/harness).
add_library(endoservo_sim
  src/geometry.cpp
  src/phantom.cpp
  src/wire.cpp
  src/force_model.cpp
  src/renderer.cpp
  src/simulator.cpp
  src/master_script.cpp
  src/anatomy.cpp)
add_library(endoservo::sim ALIAS endoservo_sim)
target_include_directories(endoservo_sim PUBLIC include)
target_link_libraries(endoservo_sim
  PUBLIC endoservo::core endoservo::opencv Eigen3::Eigen endoservo::supervisor
  PRIVATE endoservo::warnings)

