# expect: block `w`: unknown field `` for a `step` block
# expect-at: yaml_empty_field_name.yaml:5
# args: none
blocks:
  w: {type: step, "": 1}
