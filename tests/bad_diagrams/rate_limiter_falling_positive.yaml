# expect: block `r`, parameter `falling`: `falling` must be < 0 and finite
# expect-at: rate_limiter_falling_positive.yaml:6
# args: none
blocks:
  w: {type: sine}
  r: {type: rate_limiter, rising: 1, falling: 0.5, in: [w]}
record: [r]
