# supervisor: the safety state machine that alone decides which velocities reach the axes.
# Pure code (no I/O, no clock): the app feeds it the inputs and their ages every period.
add_library(endoservo_supervisor src/supervisor.cpp)
add_library(endoservo::supervisor ALIAS endoservo_supervisor)
target_include_directories(endoservo_supervisor PUBLIC include)
target_link_libraries(endoservo_supervisor PUBLIC endoservo::core PRIVATE endoservo::warnings)
