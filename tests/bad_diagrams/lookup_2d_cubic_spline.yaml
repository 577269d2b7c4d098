# expect: block `l`, parameter `interpolation`: `interpolation: cubic_spline` is not available for lookup_2d yet
# expect-at: lookup_2d_cubic_spline.yaml:6
# args: none
blocks:
  w: {type: sine}
  l: {type: lookup_2d, row_breakpoints: [0, 1], column_breakpoints: [0, 1], table: [[0, 1], [2, 3]], interpolation: cubic_spline, in: [w, w]}
record: [l]
