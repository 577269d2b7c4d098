# expect: block `b`, parameter `width`: `width` (the dead band) must be >= 0 and finite, got -1
# expect-at: backlash_width_negative.yaml:6
# args: none
blocks:
  w: {type: sine}
  b: {type: backlash, width: -1, in: [w]}
record: [b]
