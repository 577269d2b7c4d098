# expect: block `rig`, parameter `dialect`: unknown dialect `udaq28`; valid: `tom1a` (the templates of hw/PROTOCOL.md) or `udaq28lt`
# expect-at: tom1a_unknown_dialect.yaml:6
# args: none
blocks:
  c: {type: constant, value: 10}
  rig: {type: tom1a, dialect: udaq28, in: [c, c, c]}
record: [rig]
