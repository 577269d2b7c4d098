# expect: simulation option `output_step`: 0.000001 gives 1000000000001 rows over [0, 1000000], more than the row budget max_rows = 1000000
# expect-at: option_too_many_rows.yaml:4
# args: none
simulation: {stop: 1e6, output_step: 1e-6}
blocks: {}
