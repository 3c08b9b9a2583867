# Synthetic planar-region scenes shared by the planning tests and benchmarks.
add_library(quadpips_planning_scenes STATIC scenes.cpp)
quadpips_target_defaults(quadpips_planning_scenes)
target_link_libraries(quadpips_planning_scenes PUBLIC quadpips_common quadpips_source_tree Eigen3::Eigen)
