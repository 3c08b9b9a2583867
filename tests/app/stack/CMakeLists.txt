# The wired stack on the real simulation (only where the sim backend is built).
if(TARGET quadpips_hal_sim)
  quadpips_test(NAME app_stack_test SOURCES stack_test.cpp DEPS quadpips_stack LABELS stack sim wbc TIMEOUT 600)
  # Its real-time case needs the cores to itself to keep a 1 kHz schedule.
  set_tests_properties(app_stack_test PROPERTIES RUN_SERIAL TRUE)
endif()
# The swing-TO walk (walking.reference: swing_to) on the ramped stepping stones.
if(TARGET quadpips_hal_sim)
  quadpips_test(NAME app_stack_swing_to_test SOURCES stack_swing_to_test.cpp DEPS quadpips_cli LABELS stack swing_to sim TIMEOUT 600)
endif()
# The tracking trace (`trace:`): allocation-free recording, its CSV, a file it cannot write.
quadpips_test(NAME app_tracking_trace_test SOURCES tracking_trace_test.cpp DEPS quadpips_stack LABELS stack)
# The plan trace (`trace:`): allocation-free recording of every foothold plan and torso path, its CSVs.
quadpips_test(NAME app_plan_trace_test SOURCES plan_trace_test.cpp DEPS quadpips_stack LABELS stack)
