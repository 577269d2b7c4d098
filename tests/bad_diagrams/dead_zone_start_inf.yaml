# expect: block `d`, parameter `start`: `start` must be a number below inf, got inf
# expect-at: dead_zone_start_inf.yaml:6
# args: none
blocks:
  w: {type: sine}
  d: {type: dead_zone, start: .inf, end: 2, in: [w]}
record: [d]
