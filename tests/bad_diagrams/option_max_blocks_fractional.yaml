# expect: simulation option `max_blocks`: must be a whole number from 1 to 1e9, got 2.5
# expect-at: option_max_blocks_fractional.yaml:4
# args: none
simulation: {max_blocks: 2.5}
blocks: {}
