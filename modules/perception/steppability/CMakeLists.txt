# perception/steppability (issue 8, paper Sec. IV-B): CPU inference of the shipped ONNX model
# through OpenCV DNN, and the synthetic primitive-shape scene generator (on sim_stub's ray caster)
# with its CLI. labeller.*: the steppability task's call (frame in, msg::StepLabelFrame out).
# Training: tools/train.py (/usr/bin/python3, torch); model: model/.
quadpips_module(NAME perception_steppability
  SOURCES steppability.cpp labeller.cpp
  DEPS quadpips_perception_normals quadpips_common Eigen3::Eigen ${OpenCV_LIBS})
target_include_directories(quadpips_perception_steppability SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

quadpips_module(NAME perception_steppability_gen
  SOURCES scene_generator.cpp
  DEPS quadpips_perception_steppability quadpips_sim_stub quadpips_robot mujoco::mujoco opencv_xphoto)

add_executable(quadpips_stepp_gen tools/stepp_gen_main.cpp)
quadpips_target_defaults(quadpips_stepp_gen)
target_link_libraries(quadpips_stepp_gen PRIVATE quadpips_perception_steppability_gen CLI11::CLI11)
