# Haptic guidance in teleop: the pure logic (servo::RouteGuidance, roadmap::findSidePouches),
# and scripted operators who err in the simulator (label guidance).
add_executable(test_guidance test_route_guidance.cpp)
target_link_libraries(test_guidance PRIVATE endoservo::servo endoservo::roadmap GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_guidance PROPERTIES LABELS guidance)

add_executable(test_guidance_sim test_guidance_sim.cpp)
target_link_libraries(test_guidance_sim PRIVATE endoservo::harness GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_guidance_sim DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS guidance)
