# expect: block `f`, parameter `expr`: unknown name 'Kq': an fcn expression may use its inputs u1..u1 and the diagram's parameters in "Kq*u1" at column 1
# expect-at: fcn_unknown_name.yaml:8
# args: none
params:
  Kp: 2
blocks:
  w: {type: sine}
  f: {type: fcn, expr: "Kq*u1", in: [w]}
record: [f]
