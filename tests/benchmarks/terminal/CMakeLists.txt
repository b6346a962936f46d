# bench_terminal: the terminal's period lateness, frame -> RPDO and heartbeat under a procedure's
# load (live view, LCM at the robot's rates, a roadmap every 5 s, a hog per core) beside
# cyclictest's floor. A bench app printing its figures, run by hand under scripts/netns-run.sh;
# bench_terminal_smoke checks that it runs and measures a loop in auto, never how fast.
add_library(endoservo_bench_machine_floor STATIC machine_floor.cpp)
target_link_libraries(endoservo_bench_machine_floor PRIVATE endoservo::warnings)
add_executable(bench_terminal bench_terminal.cpp terminal_load.cpp threaded_terminal.cpp)
target_include_directories(bench_terminal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_terminal PRIVATE endoservo_bench_machine_floor endoservo_bench_scene
                      endoservo_servo_display endoservo::control endoservo::harness endoservo::warnings)
