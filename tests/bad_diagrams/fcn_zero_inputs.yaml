# expect: block `f`, parameter `inputs`: `inputs` must be an integer from 1 to 100, got 0
# expect-at: fcn_zero_inputs.yaml:5
# args: none
blocks:
  f: {type: fcn, expr: "1", inputs: 0}
record: [f]
