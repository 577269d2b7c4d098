# expect: block `l`, parameter `extrapolation`: `extrapolation: linear` needs `interpolation: linear` or `cubic_spline`
# expect-at: lookup_flat_linear_extrapolation.yaml:6
# args: none
blocks:
  w: {type: sine}
  l: {type: lookup_1d, breakpoints: [0, 1], table: [0, 1], interpolation: flat, extrapolation: linear, in: [w]}
record: [l]
