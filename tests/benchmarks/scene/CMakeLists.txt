# The recorded 1024x1024 scene that the timing benchmarks feed the terminal (bench_servo,
# bench_terminal).
add_library(endoservo_bench_scene STATIC recorded_scene.cpp)
target_include_directories(endoservo_bench_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoservo_bench_scene PUBLIC endoservo::harness PRIVATE endoservo::warnings)
