# Steppability (issue 8): generator determinism and label policy, the shipped model's IoU on the
# committed fixture frames, the barriers of the obstructed balance beam in the egocan floor (labels
# inserted with each frame, and through the asynchronous path: the labeller at 5 Hz, its labels
# applied to the egocan with each labelled frame's pose), and a training smoke test (skipped,
# saying so, where /usr/bin/python3 lacks torch).
quadpips_test(NAME perception_steppability_test
  SOURCES generator_test.cpp model_test.cpp egocan_barrier_test.cpp async_labels_test.cpp
  DEPS quadpips_perception_steppability_gen quadpips_perception_egocan quadpips_robot
  LABELS steppability TIMEOUT 300)

set(QUADPIPS_STEPP_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch for the steppability training smoke test")
add_test(NAME perception_steppability_train_smoke
  COMMAND ${QUADPIPS_STEPP_PYTHON} ${PROJECT_SOURCE_DIR}/modules/perception/steppability/tools/train.py
          --data ${CMAKE_CURRENT_SOURCE_DIR}/data/synthetic --max-frames 16 --iters 3 --eval-every 3
          --eval-frames 4 --batch 4 --out ${CMAKE_CURRENT_BINARY_DIR}/train_smoke)
# train.py exits 77 when torch is missing: ctest reports the test as skipped.
set_tests_properties(perception_steppability_train_smoke PROPERTIES LABELS steppability TIMEOUT 300
  SKIP_RETURN_CODE 77)
