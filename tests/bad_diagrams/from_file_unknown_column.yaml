# expect: no column `temp`; the columns are t, y
# expect-at: from_file_unknown_column.yaml:5
# args: none
blocks:
  f: {type: from_file, file: lib/from_file_bad_number.csv, columns: temp}
record: [f]
