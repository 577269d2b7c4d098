# expect: block `p4`: with this block the diagram declares 10000005 switching times over [0.0, 10.0], more than the step budget max_steps = 10000000
# expect-at: pulses_beyond_step_budget.yaml:10
# args: none
simulation: {stop: 10, output_step: 1}
blocks:
  p0: {type: pulse, period: 1e-5}
  p1: {type: pulse, period: 1e-5}
  p2: {type: pulse, period: 1e-5}
  p3: {type: pulse, period: 1e-5}
  p4: {type: pulse, period: 1e-5}
