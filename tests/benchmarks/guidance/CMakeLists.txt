# bench_guidance: the haptic guidance experiment. Scripted teleop operators who err reach the
# target with and without the terminal's guidance, on the paper's phantom, the side-wall
# aneurysm phantom and generated anatomies; prints per case the time to target and the wrong-
# branch entries both ways, and their sums (a bench app printing its figures; not a ctest test).
add_executable(bench_guidance bench_guidance.cpp)
target_link_libraries(bench_guidance PRIVATE endoservo::harness CLI11::CLI11 endoservo::warnings)
