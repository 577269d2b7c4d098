# expect: block `c`, parameter `kb`: `kb` must be >= 0 and finite, got -1
# expect-at: pid_negative_kb.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, upper: 1, anti_windup: back_calculation, kb: -1, in: [e]}
record: [c]
