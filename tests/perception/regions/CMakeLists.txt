# Tests of perception/regions (label regions), and the analytic terrain support shared with the
# superpixels and elevation-map tests and the region benchmarks.
add_library(quadpips_regions_scenes STATIC scenes.cpp viz.cpp)
quadpips_target_defaults(quadpips_regions_scenes)
target_include_directories(quadpips_regions_scenes SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(quadpips_regions_scenes PUBLIC quadpips_perception_elevation_map
  quadpips_perception_regions quadpips_perception_superpixels quadpips_common ${OpenCV_LIBS})

quadpips_test(NAME perception_regions_test SOURCES regions_test.cpp
  DEPS quadpips_regions_scenes LABELS regions)

# The issue's figures on the simulator's worlds through the whole pipeline (sim depth -> normals ->
# egocan -> superpixels -> regions, and the elevation-map baseline on the same frames).
quadpips_test(NAME perception_regions_sim_test SOURCES regions_sim_test.cpp
  DEPS quadpips_regions_scenes quadpips_test_sim_frames quadpips_perception_egocan LABELS regions)
