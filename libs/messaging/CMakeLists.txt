# messaging: the typed LCM layer. Publish and subscribe the endoservo_lcm types with every
# received message checked (wire lengths, then content) and bad ones counted, reported once per
# second per channel and dropped; the latest value with its age; frames to and from images.
add_library(endoservo_messaging
  src/bus.cpp
  src/config.cpp
  src/frame_codec.cpp
  src/validate.cpp
  src/wire_check.cpp)
add_library(endoservo::messaging ALIAS endoservo_messaging)
target_include_directories(endoservo_messaging PUBLIC include)
target_link_libraries(endoservo_messaging
  PUBLIC endoservo::lcm_types endoservo::core endoservo::tracking endoservo::opencv
  PRIVATE endoservo::warnings)
