# expect: block `p`: switching times 5e-301 and 1e-300 are closer than the time resolution of this run (1e-12): its period is too small for the horizon
# expect-at: pulse_period_too_small_for_horizon.yaml:6
# args: none
simulation: {stop: 1}
blocks:
  p: {type: pulse, period: 1e-300}
record: [p]
