quadpips_bench(NAME bench_sim SOURCES sim_bench.cpp DEPS quadpips_sim_stub quadpips_source_tree)
