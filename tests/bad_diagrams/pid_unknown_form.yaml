# expect: block `c`, parameter `form`: `form` must be "parallel" or "ideal", got "series"
# expect-at: pid_unknown_form.yaml:6
# args: none
blocks:
  e: {type: sine}
  c: {type: pid, form: series, in: [e]}
record: [c]
