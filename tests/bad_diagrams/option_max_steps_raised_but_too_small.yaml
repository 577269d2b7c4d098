# expect: the step budget max_steps = 100 is spent
# expect-at: none
# args: --max-steps 100
simulation: {stop: 100, rtol: 1e-10}
blocks:
  w: {type: sine, frequency: 10}
  i: {type: integrator, in: [w]}
record: [i]
