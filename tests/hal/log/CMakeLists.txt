# hal/log: the .qlog format, the recording wrapper and the replay backend (label hal).
quadpips_test(NAME hal_log_format_test SOURCES log_format_test.cpp DEPS quadpips_hal_log LABELS hal TIMEOUT 60)
quadpips_test(NAME hal_log_recording_test SOURCES recording_hal_test.cpp DEPS quadpips_hal_log LABELS hal TIMEOUT 60)
quadpips_test(NAME hal_log_replay_sim_test SOURCES replay_sim_test.cpp DEPS quadpips_hal_log quadpips_hal_sim
  LABELS hal TIMEOUT 120)
