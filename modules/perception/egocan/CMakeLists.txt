# perception/egocan: the legged egocan (egocylinder + lower/upper caps, 5 channels), its insert /
# propagate / publish steps and the task-ready pipeline (conditioning -> normals -> egocan).
quadpips_module(NAME perception_egocan
  SOURCES egocan.cpp egocan_config.cpp floor_profile.cpp
  DEPS quadpips_perception_normals quadpips_common Eigen3::Eigen)
# Hot image loops: -O3 lets GCC vectorise them (-O2 in GCC 12 only vectorises trivially);
# -fno-math-errno -fno-trapping-math let it vectorise sqrt and if-convert selects (nothing here
# reads errno or FP exception flags; results are unchanged: no reassociation, no fast-math).
target_compile_options(quadpips_perception_egocan PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3> -fno-math-errno -fno-trapping-math)
