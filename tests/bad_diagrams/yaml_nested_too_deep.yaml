# expect: lists and maps nested more than 64 levels deep
# expect-at: yaml_nested_too_deep.yaml:7:76
# args: none
blocks:
  w: {type: step, time: 1}
record: [w]
params: {K: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]}
