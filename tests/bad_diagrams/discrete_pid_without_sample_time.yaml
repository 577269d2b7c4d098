# expect: block `c`, parameter `sample_time`: `discrete_pid` needs `sample_time`
# expect-at: discrete_pid_without_sample_time.yaml:6
# args: none
blocks:
  e: {type: constant, value: 1}
  c: {type: discrete_pid, p: 2, i: 1, in: [e]}
record: [c]
