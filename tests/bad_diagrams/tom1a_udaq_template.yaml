# expect: block `rig`, parameter `reply`: `dialect: udaq28lt` has no `reply:` template
# expect-at: tom1a_udaq_template.yaml:6
# args: none
blocks:
  c: {type: constant, value: 10}
  rig: {type: tom1a, dialect: udaq28lt, reply: "R {temperature}", in: [c, c, c]}
record: [rig.temperature]
