# expect: block `d`, parameter `end`: `end` (-1) must be >= `start` (1)
# expect-at: dead_zone_reversed.yaml:6
# args: none
blocks:
  w: {type: sine}
  d: {type: dead_zone, start: 1, end: -1, in: [w]}
record: [d]
