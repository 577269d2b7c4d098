# expect: lib/from_file_bad_number.csv:3: column `y`: `abc` is not a finite number
# expect-at: from_file_bad_number.yaml:5
# args: none
blocks:
  f: {type: from_file, file: lib/from_file_bad_number.csv}
record: [f]
