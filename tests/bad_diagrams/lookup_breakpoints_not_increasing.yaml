# expect: block `l`, parameter `breakpoints`: `breakpoints` must be strictly increasing: element 3 (1) is not above element 2 (2)
# expect-at: lookup_breakpoints_not_increasing.yaml:8
# args: none
blocks:
  w: {type: sine}
  l:
    type: lookup_1d
    breakpoints: [0, 2, 1]
    table: [0, 1, 2]
    in: [w]
record: [l]
