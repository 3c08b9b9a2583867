quadpips_test(NAME app_executive_test SOURCES executive_test.cpp schedulability_test.cpp task_stats_test.cpp
  DEPS quadpips_executive LABELS foundation)
quadpips_test(NAME app_executive_let_test SOURCES let_test.cpp DEPS quadpips_executive LABELS foundation TIMEOUT 300)
set_tests_properties(app_executive_let_test PROPERTIES RUN_SERIAL TRUE)  # real-time releases
