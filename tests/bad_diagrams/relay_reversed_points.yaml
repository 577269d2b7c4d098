# expect: block `r`, parameter `on_point`: `on_point` (-0.5) must be >= `off_point` (0.5)
# expect-at: relay_reversed_points.yaml:6
# args: none
blocks:
  w: {type: sine}
  r: {type: relay, on_point: -0.5, off_point: 0.5, in: [w]}
record: [r]
