# bench_junctions: the roadmap's graph and planned bifurcations against the generated
# anatomies' truth, over many seeds and the three frame sizes (a bench app printing its
# figures; not a ctest test).
add_executable(bench_junctions bench_junctions.cpp ${CMAKE_SOURCE_DIR}/tests/roadmap/junction_truth.cpp)
target_link_libraries(bench_junctions PRIVATE endoservo::roadmap endoservo::sim CLI11::CLI11 endoservo::warnings)
target_include_directories(bench_junctions PRIVATE ${CMAKE_SOURCE_DIR}/tests/roadmap)
