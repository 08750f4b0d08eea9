# a backend that does not exist
# expect-key: backend.type
# expect: must be one of
name: bad
backend:
  type: kubernetes
