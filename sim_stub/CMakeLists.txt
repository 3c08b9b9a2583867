# sim_stub: deterministic MuJoCo simulation of the robots on the benchmark worlds (issue 3):
# world files, URDF -> MJCF, terrain ray casting (depth camera, labels), sensor noise, trial judge.
# It knows nothing of the HAL; hal/sim wraps it as the `sim` backend.
quadpips_module(NAME sim_stub
  SOURCES world.cpp mjcf.cpp terrain.cpp terrain_regions.cpp depth_camera.cpp judge.cpp simulator.cpp visualize.cpp
  DEPS quadpips_common quadpips_robot mujoco::mujoco Eigen3::Eigen ${urdfdom_LIBRARIES} ${OpenCV_LIBS})
target_include_directories(quadpips_sim_stub SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_include_directories(quadpips_sim_stub SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
