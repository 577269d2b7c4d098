# expect: block `fi`, parameter `tf`: Niy(n, To, Td) needs an integer observer order n >= 2, got n = 1 in "Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)"
# expect-at: tf_niy_order_below_two.yaml:7
# args: none
params: {n: 1, To: 0.3, Td: 0.3, Km: 0.01}
blocks:
  w: {type: step}
  fi: {type: transfer_fcn, tf: "Km*s*Niy(n, To, Td)/(1 + To*s)^(n-1)", in: [w]}
record: [fi]
