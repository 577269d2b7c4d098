# The leaf of tests/bad_diagrams/subsystem_bomb.yaml.
blocks:
  u: {type: inport}
  g: {type: gain, gain: 2, in: [u]}
  y: {type: outport, in: [g]}
