# perception/depth_check: the health check of each raw depth frame before anything uses it
# (header, out-of-range values, too few valid pixels, a frozen stream, a sudden loss of pixels).
quadpips_module(NAME perception_depth_check SOURCES depth_check.cpp DEPS quadpips_common)
