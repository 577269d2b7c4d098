# Includes the next file three times (tests/bad_diagrams/subsystem_bomb.yaml).
blocks:
  u: {type: inport}
  s0: {type: subsystem, file: bomb3.yaml, in: [u]}
  s1: {type: subsystem, file: bomb3.yaml, in: [u]}
  s2: {type: subsystem, file: bomb3.yaml, in: [u]}
  y: {type: outport, in: [s0]}
