# expect: block `n`, parameter `variance`: `variance` must be >= 0 and finite, got -0.5
# expect-at: gaussian_noise_negative_variance.yaml:5
# args: none
blocks:
  n: {type: gaussian_noise, variance: -0.5, sample_time: 0.1}
record: [n]
