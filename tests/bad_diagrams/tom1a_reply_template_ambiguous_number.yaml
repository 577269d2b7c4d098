# expect: block `rig`, parameter `reply`: bad template "R {temperature}.{light}": `{temperature}` is followed directly by `.`, which could continue its number: put a space or another character between them
# expect-at: tom1a_reply_template_ambiguous_number.yaml:6
# args: none
blocks:
  c: {type: constant, value: 10}
  rig: {type: tom1a, reply: "R {temperature}.{light}", log: rig.csv, in: [c, c, c]}
record: [rig]
