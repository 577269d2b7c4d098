# expect: block `c`, parameter `kb`: `kb` is the back-calculation gain: set `anti_windup: back_calculation` to use it
# expect-at: pid_kb_without_back_calculation.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, upper: 1, kb: 2, in: [e]}
record: [c]
