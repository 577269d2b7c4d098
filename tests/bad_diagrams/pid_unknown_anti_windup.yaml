# expect: block `c`, parameter `anti_windup`: `anti_windup` must be "none", "clamping" or "back_calculation", got "conditional"
# expect-at: pid_unknown_anti_windup.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, upper: 1, anti_windup: conditional, in: [e]}
record: [c]
