# expect: block `z`, parameter `sample_time`: the sample time 1e-5 limits every step, so [0, 1000] takes at least 100000000 steps, more than the step budget max_steps = 10000000
# expect-at: sample_time_below_step_budget.yaml:7
# args: none
simulation: {stop: 1000, output_step: 1}
blocks:
  w: {type: sine}
  z: {type: zero_order_hold, sample_time: 1e-5, in: [w]}
record: [z]
