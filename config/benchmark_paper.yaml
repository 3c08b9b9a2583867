# The paper's benchmark results (Sec. VIII-B, ANYmal C in Gazebo): successes of 10 trials per
# world and method, as ../shared/PARAMETERS.md "Paper results to beat" reads them from the text.
# A method absent from a world: the paper does not state its count. Read by `quadpips eval` for
# the bars beside ours in report.html.
successes_of_10:
  ramp: {emmpc: 9, smpc: 10, quadpips: 10}
  stairs: {emmpc: 10, smpc: 10, quadpips: 9}
  rubble: {emmpc: 9, smpc: 8, quadpips: 10}
  pegboard: {emmpc: 7, smpc: 10, quadpips: 8}
  balance_beam: {emmpc: 10, smpc: 9, quadpips: 10}
  ramped_balance_beam: {emmpc: 1, smpc: 9, quadpips: 8}
  ramped_stepping_stones: {emmpc: 0, smpc: 9, quadpips: 9}
  sparse_stepping_stones: {emmpc: 0, smpc: 3, quadpips: 8}
  obstructed_balance_beam: {emmpc: 1}
  winding_balance_beam: {quadpips: 9}
