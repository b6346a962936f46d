# bench_servo: frame-to-CAN latency and CPU use of the servo app's loop at 30 and 120 fps,
# 1024x1024 grey (a bench app printing its figures; not a ctest test).
add_executable(bench_servo bench_servo.cpp)
target_link_libraries(bench_servo PRIVATE endoservo::harness endoservo_bench_scene endoservo::warnings)
