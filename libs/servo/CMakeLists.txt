# servo: the visual servo (ViSP vpServo) from the tracked tip's image position to the slave's
# push-pull and rotation velocities, with an online (probing + Broyden) image Jacobian.
add_library(endoservo_servo
  src/route.cpp src/servo_params.cpp src/servo_phase.cpp src/jacobian_estimator.cpp
  src/bifurcation_sweep.cpp src/final_approach.cpp src/stall_recovery.cpp src/tip_servo.cpp
  src/route_guidance.cpp src/branch_check.cpp src/excuse_watch.cpp)
add_library(endoservo::servo ALIAS endoservo_servo)
target_include_directories(endoservo_servo PUBLIC include)
target_link_libraries(endoservo_servo
  PUBLIC endoservo::core Eigen3::Eigen
  PRIVATE endoservo::visp endoservo::warnings)
