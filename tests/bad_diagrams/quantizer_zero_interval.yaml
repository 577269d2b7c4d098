# expect: block `q`, parameter `interval`: `interval` must be > 0 and finite, got 0
# expect-at: quantizer_zero_interval.yaml:6
# args: none
blocks:
  w: {type: sine}
  q: {type: quantizer, interval: 0, in: [w]}
record: [q]
