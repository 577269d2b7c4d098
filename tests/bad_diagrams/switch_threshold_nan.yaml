# expect: block `s`, parameter `threshold`: `threshold` must be a finite number, got NaN
# expect-at: switch_threshold_nan.yaml:7
# args: none
blocks:
  w: {type: sine}
  c: {type: constant, value: 1}
  s: {type: switch, threshold: .nan, in: [c, w, w]}
record: [s]
