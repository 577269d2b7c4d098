# expect: block `c`, input `y`: input `y` is not connected
# expect-at: pid_two_dof_missing_measurement.yaml:6
# args: none
blocks:
  w: {type: step}
  c: {type: pid, dof: 2, in: {r: w}}
record: [c]
