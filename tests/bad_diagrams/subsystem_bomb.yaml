# expect: block `s/s1/s1/g`: the diagram has more than 30 blocks with its subsystems flattened (reached through
# expect-at: lib/bomb3.yaml:4
# args: none
simulation: {max_blocks: 30}
blocks:
  c: {type: constant, value: 1}
  s: {type: subsystem, file: lib/bomb1.yaml, in: [c]}
record: [s]
