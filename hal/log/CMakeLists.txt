# hal/log: the versioned .qlog format, the recording wrapper (any backend) and the `replay` backend.
quadpips_module(NAME hal_log
  SOURCES log_format.cpp recording_hal.cpp replay_hal.cpp
  DEPS quadpips_hal Threads::Threads)
