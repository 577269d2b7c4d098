# expect: block `c`, parameter `dof`: `dof` must be an integer from 1 to 2, got 3
# expect-at: pid_dof_three.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, dof: 3, in: [e]}
record: [c]
