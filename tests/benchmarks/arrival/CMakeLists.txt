# bench_arrival: the main job over many runs, in real time under a CPU hog on every core and
# in simulated time over seeds, noise, breathing phases and both routes; prints the arrival
# rate, time to target over the speed-limit bound, final error and holds (a bench app printing
# its figures; not a ctest test).
add_executable(bench_arrival bench_arrival.cpp)
target_link_libraries(bench_arrival PRIVATE endoservo::harness CLI11::CLI11 endoservo::warnings)
