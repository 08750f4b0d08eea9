# a key the schema does not have
# expect-key: colour
# expect: unknown key
name: bad
colour: red
