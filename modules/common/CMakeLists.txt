# modules/common: ring buffers, LET channels, frame pool, messages, clock, math, config.
quadpips_module(NAME common
  SOURCES config/config.cpp clock.cpp
  DEPS Eigen3::Eigen ${QUADPIPS_YAML} Threads::Threads)

# Test support (linked into every quadpips_test): heap-allocation counting; running the binary.
add_library(quadpips_testing STATIC testing/alloc_counter.cpp testing/subprocess.cpp)
quadpips_target_defaults(quadpips_testing)
quadpips_add_room(robot)
