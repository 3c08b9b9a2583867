quadpips_module(NAME control_monitor SOURCES monitor.cpp monitor_config.cpp DEPS quadpips_common)
