# expect: block `s`, input `ctrl`: input `ctrl` is not connected
# expect-at: switch_ctrl_unconnected.yaml:7
# args: none
blocks:
  w: {type: sine}
  c: {type: constant, value: 1}
  s: {type: switch, in: {in1: c, in2: w}}
record: [s]
