# expect: simulation option `zero_crossing_interval`: 0.000001 checks zero crossings at more than 1e9 points over [0, 1000000]
# expect-at: option_zero_crossing_interval.yaml:4
# args: none
simulation: {stop: 1e6, zero_crossing_interval: 1e-6}
blocks: {}
