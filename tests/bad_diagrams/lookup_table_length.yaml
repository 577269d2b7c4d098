# expect: block `l`, parameter `table`: `table` has 2 values but `breakpoints` has 3: give one value per breakpoint
# expect-at: lookup_table_length.yaml:9
# args: none
blocks:
  w: {type: sine}
  l:
    type: lookup_1d
    breakpoints: [0, 1, 2]
    table: [0, 1]
    in: [w]
record: [l]
