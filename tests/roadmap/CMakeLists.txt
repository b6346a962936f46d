# Tests of the route planner and the motion estimator. The planner sees only pixels; the tests
# use the simulator to render roadmaps and to judge the planned route against the phantom's
# true centreline.
add_executable(test_roadmap roadmap_test_support.cpp junction_truth.cpp test_planner.cpp test_planner_accuracy.cpp test_motion.cpp
               test_planner_steps.cpp test_planner_anatomies.cpp)
target_link_libraries(test_roadmap PRIVATE endoservo::roadmap endoservo::sim GTest::gtest_main
                      endoservo::warnings)
# The planner's steps are tested on their own through the library's internal headers.
target_include_directories(test_roadmap PRIVATE ${CMAKE_SOURCE_DIR}/libs/roadmap/src)
gtest_discover_tests(test_roadmap DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
