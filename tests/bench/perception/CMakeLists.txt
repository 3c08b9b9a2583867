# Perception benchmarks (linked into `quadpips bench`). Later perception rooms append their entries.
quadpips_bench(NAME bench_perception_normals SOURCES normals_bench.cpp
  DEPS quadpips_perception_normals quadpips_test_depth_scene)
quadpips_bench(NAME bench_perception_egocan SOURCES egocan_bench.cpp
  DEPS quadpips_perception_egocan quadpips_test_depth_scene)
quadpips_add_room(regions)
quadpips_bench(NAME bench_perception_steppability SOURCES steppability_bench.cpp
  DEPS quadpips_perception_steppability_gen quadpips_perception_egocan quadpips_source_tree)
