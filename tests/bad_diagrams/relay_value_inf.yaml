# expect: block `r`, parameter `on_value`: `on_value` must be a finite number, got inf
# expect-at: relay_value_inf.yaml:6
# args: none
blocks:
  w: {type: sine}
  r: {type: relay, on_value: 1/0, in: [w]}
record: [r]
