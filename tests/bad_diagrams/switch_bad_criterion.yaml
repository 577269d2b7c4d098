# expect: block `s`, parameter `criterion`: `criterion` must be "u2 >= threshold", "u2 > threshold" or "u2 != 0", got "u2 < threshold"
# expect-at: switch_bad_criterion.yaml:7
# args: none
blocks:
  w: {type: sine}
  c: {type: constant, value: 1}
  s: {type: switch, criterion: "u2 < threshold", in: {in1: c, ctrl: w, in2: w}}
record: [s]
