# modules/common: ring buffers, LET channels, frame pool, messages, clock, math, config.
quadpips_module(NAME common
  SOURCES config/config.cpp clock.cpp
  DEPS Eigen3::Eigen ${QUADPIPS_YAML} Threads::Threads)

# Test support (linked into every quadpips_test): heap-allocation counting; running the binary;
# files of the source tree (alone for the benchmarks, which the product binary links: they must
# not bring the allocation counter's operator new).
add_library(quadpips_source_tree STATIC testing/source_tree.cpp)
quadpips_target_defaults(quadpips_source_tree)
target_compile_definitions(quadpips_source_tree PRIVATE QUADPIPS_SOURCE_TREE="${PROJECT_SOURCE_DIR}")
add_library(quadpips_testing STATIC testing/alloc_counter.cpp testing/csv.cpp testing/subprocess.cpp)
quadpips_target_defaults(quadpips_testing)
target_link_libraries(quadpips_testing PUBLIC quadpips_source_tree)
quadpips_add_room(robot)
