# a name that cannot be a directory name
# expect-key: name
# expect: must be letters, digits
name: "my campaign!"
