# expect: block `c`, parameter `b`: `b` is a setpoint weight of the 2DOF controller: set `dof: 2` (inputs r, y) to use it
# expect-at: pid_weight_in_one_dof.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, b: 0.5, in: [e]}
record: [c]
