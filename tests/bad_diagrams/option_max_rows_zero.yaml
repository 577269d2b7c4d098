# expect: simulation option `max_rows`: must be a whole number from 1 to 9e15, got 0
# expect-at: option_max_rows_zero.yaml:4
# args: none
simulation: {max_rows: 0}
blocks: {}
