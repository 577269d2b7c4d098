# expect: block `f`, parameter `expr`: 'u3' is not an input: this fcn has inputs u1..u2 (set `inputs`) in "u1 - u3" at column 6
# expect-at: fcn_input_out_of_range.yaml:6
# args: none
blocks:
  w: {type: sine}
  f: {type: fcn, expr: "u1 - u3", inputs: 2, in: [w, w]}
record: [f]
