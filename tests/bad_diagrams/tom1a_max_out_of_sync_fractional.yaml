# expect: block `rig`, parameter `max_out_of_sync`: `max_out_of_sync` must be a whole number >= 0, got 2.5
# expect-at: tom1a_max_out_of_sync_fractional.yaml:6
# args: none
blocks:
  c: {type: constant, value: 10}
  rig: {type: tom1a, max_out_of_sync: 2.5, log: rig.csv, in: [c, c, c]}
record: [rig]
