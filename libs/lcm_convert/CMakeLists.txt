# lcm_convert: every conversion between an LCM message (lcm_types/) and a domain type
# (supervisor states, reasons and mode requests, tracker status and boxes, axis states), as
# explicit maps in one place, so no code relies on two enums being numbered alike.
add_library(endoservo_lcm_convert src/lcm_convert.cpp)
add_library(endoservo::lcm_convert ALIAS endoservo_lcm_convert)
target_include_directories(endoservo_lcm_convert PUBLIC include)
target_link_libraries(endoservo_lcm_convert
  PUBLIC endoservo::lcm_types endoservo::supervisor endoservo::tracking endoservo::axes endoservo::servo endoservo::core
  PRIVATE endoservo::warnings)
