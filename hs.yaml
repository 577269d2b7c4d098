simulation: {stop: 10, solver: rk4, step: 0.02}
blocks:
  b: {type: constant, value: 50}
  rig: {type: tom1a, backend: "tcp:127.0.0.1:", connect_timeout: 20, in: {bulb: b, fan: b, led: b}}
record: [rig.temperature]
