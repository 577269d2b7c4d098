# expect: block `fi`, parameter `tf`: unknown function 'NIy' (did you mean 'Niy'?) in "Km*s*NIy(n, To, Td)/(1 + To*s)^(n-1)" at column 6
# expect-at: tf_unknown_function_near_niy.yaml:8
# args: none
params: {n: 2, To: 0.3, Td: 0.3, Km: 0.01}
blocks:
  w: {type: step}
  # The paper's N_iy (64) is `Niy`, registered by the paper crate; case matters.
  fi: {type: transfer_fcn, tf: "Km*s*NIy(n, To, Td)/(1 + To*s)^(n-1)", in: [w]}
record: [fi]
