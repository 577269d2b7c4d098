# expect: unknown block type `\u{1b}[31mred\u{1b}[0m`
# expect-at: unknown_block_type_with_escapes.yaml:5
# args: none
blocks:
  w: {type: "\e[31mred\e[0m"}
