# expect: block `l`, parameter `column_breakpoints`: `column_breakpoints` element 2 must be a finite number, got NaN
# expect-at: lookup_2d_column_breakpoints_nan.yaml:6
# args: none
blocks:
  w: {type: sine}
  l: {type: lookup_2d, row_breakpoints: [0, 1], column_breakpoints: [0, .nan], table: [[0, 1], [2, 3]], in: [w, w]}
record: [l]
