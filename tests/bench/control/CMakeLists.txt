# Control benchmarks (linked into `quadpips bench`). Later control rooms append their entries.
quadpips_bench(NAME bench_control_model SOURCES model_bench.cpp DEPS quadpips_control_model quadpips_source_tree)
quadpips_bench(NAME bench_control_qp SOURCES qp_bench.cpp DEPS quadpips_control_qp)
quadpips_bench(NAME bench_control_wbc SOURCES wbc_bench.cpp DEPS quadpips_control_wbc quadpips_control_estimator quadpips_robot quadpips_source_tree)
quadpips_bench(NAME bench_control_mpc SOURCES mpc_bench.cpp ../../control/mpc/mpc_ipopt.cpp DEPS quadpips_control_mpc PkgConfig::IPOPT quadpips_source_tree)
