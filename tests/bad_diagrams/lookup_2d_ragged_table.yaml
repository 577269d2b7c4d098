# expect: block `l`, parameter `table`: `table` row 2 has 1 values but `column_breakpoints` has 2
# expect-at: lookup_2d_ragged_table.yaml:10
# args: none
blocks:
  w: {type: sine}
  l:
    type: lookup_2d
    row_breakpoints: [0, 1]
    column_breakpoints: [0, 1]
    table: [[0, 1], [2]]
    in: [w, w]
record: [l]
