# expect: parameter ``: is not a valid name
# expect-at: param_empty_name.yaml:4
# args: none
params: {"": 1}
blocks: {}
