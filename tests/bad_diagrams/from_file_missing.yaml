# expect: block `f`, parameter `file`: cannot read
# expect-at: from_file_missing.yaml:5
# args: none
blocks:
  f: {type: from_file, file: no_such_data.csv}
record: [f]
