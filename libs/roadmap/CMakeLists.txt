# roadmap: route planning from a roadmap image on the terminal (vesselness, centreline graph,
# shortest path, bifurcation sides) and the anatomy's motion between the roadmap and the live
# frames. Sees only pixels: no dependency on the simulator.
add_library(endoservo_roadmap
  src/planner.cpp src/params.cpp
  src/vesselness.cpp src/skeleton_graph.cpp src/graph_prune.cpp
  src/polyline.cpp src/running_median.cpp
  src/snap.cpp src/shortest_path.cpp src/route_polyline.cpp src/branch_side.cpp
  src/walls.cpp src/junction_centring.cpp src/route_smoothing.cpp src/bifurcation_marks.cpp
  src/motion.cpp src/side_pouch.cpp)
add_library(endoservo::roadmap ALIAS endoservo_roadmap)
target_include_directories(endoservo_roadmap PUBLIC include)
target_link_libraries(endoservo_roadmap
  PUBLIC endoservo::core endoservo::opencv Eigen3::Eigen
  PRIVATE endoservo::warnings)
