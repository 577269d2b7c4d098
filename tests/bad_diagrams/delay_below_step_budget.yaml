# expect: block `d`, parameter `delay`: the delay 1e-9 limits every step, so [0, 10] takes at least 10000000000 steps, more than the step budget max_steps = 10000000
# expect-at: delay_below_step_budget.yaml:6
# args: none
blocks:
  w: {type: sine}
  d: {type: transport_delay, delay: 1e-9, in: [w]}
record: [d]
