# expect: block `c`, parameter `n`: `n` must be > 0 and finite, got 0
# expect-at: pid_filter_coefficient_zero.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, d: 1, n: 0, in: [e]}
record: [c]
