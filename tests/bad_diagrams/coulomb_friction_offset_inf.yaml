# expect: block `f`, parameter `offset`: `offset` must be a finite number, got -inf
# expect-at: coulomb_friction_offset_inf.yaml:6
# args: none
blocks:
  w: {type: sine}
  f: {type: coulomb_viscous_friction, offset: -.inf, in: [w]}
record: [f]
