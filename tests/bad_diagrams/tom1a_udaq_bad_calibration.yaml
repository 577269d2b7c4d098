# expect: block `rig`, parameter `cal_temperature`: bad calibration `row/40.96` for `temperature`: unknown name `row` (only `raw` is known); write an expression of `raw`
# expect-at: tom1a_udaq_bad_calibration.yaml:6
# args: none
blocks:
  c: {type: constant, value: 10}
  rig: {type: tom1a, dialect: udaq28lt, cal_temperature: row/40.96, in: [c, c, c]}
record: [rig.temperature]
