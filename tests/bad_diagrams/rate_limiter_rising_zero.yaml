# expect: block `r`, parameter `rising`: `rising` must be > 0 and finite
# expect-at: rate_limiter_rising_zero.yaml:6
# args: none
blocks:
  w: {type: sine}
  r: {type: rate_limiter, rising: 0, in: [w]}
record: [r]
