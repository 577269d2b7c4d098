# expect: block `c`, parameter `t1`: `t1` must be > 0 and finite, got 0
# expect-at: chirp_zero_target_time.yaml:5
# args: none
blocks:
  c: {type: chirp, f0: 0.1, f1: 1, t1: 0}
record: [c]
