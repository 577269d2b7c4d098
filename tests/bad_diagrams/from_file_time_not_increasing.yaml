# expect: lib/from_file_time_repeated.csv:4: time 0.5 is not after the previous time 0.5 (line 3): the time column `t` must be strictly increasing
# expect-at: from_file_time_not_increasing.yaml:5
# args: none
blocks:
  f: {type: from_file, file: lib/from_file_time_repeated.csv}
record: [f]
