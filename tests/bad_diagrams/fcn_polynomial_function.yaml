# expect: block `f`, parameter `expr`: Niy() gives a polynomial in s: it is only allowed in a transfer function in "u1*Niy(2, 0.3, 0.3)" at column 4
# expect-at: fcn_polynomial_function.yaml:6
# args: none
blocks:
  w: {type: sine}
  f: {type: fcn, expr: "u1*Niy(2, 0.3, 0.3)", in: [w]}
record: [f]
