# expect: block `l`, parameter `interpolation`: `interpolation` must be "linear", "nearest", "flat" or "cubic_spline", got "akima"
# expect-at: lookup_unknown_interpolation.yaml:6
# args: none
blocks:
  w: {type: sine}
  l: {type: lookup_1d, breakpoints: [0, 1], table: [0, 1], interpolation: akima, in: [w]}
record: [l]
