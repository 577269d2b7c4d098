# expect: block `l`, parameter `breakpoints`: `breakpoints` needs at least 2 values, got 1
# expect-at: lookup_one_breakpoint.yaml:6
# args: none
blocks:
  w: {type: sine}
  l: {type: lookup_1d, breakpoints: [0], table: [1], in: [w]}
record: [l]
