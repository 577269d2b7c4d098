# expect: block `c`, parameter `upper`: `upper` (-1) must be >= `lower` (1)
# expect-at: pid_reversed_limits.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, upper: -1, lower: 1, in: [e]}
record: [c]
