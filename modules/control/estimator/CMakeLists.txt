quadpips_module(NAME control_estimator SOURCES estimator.cpp DEPS quadpips_control_model quadpips_common Eigen3::Eigen)
