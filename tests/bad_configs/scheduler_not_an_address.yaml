# no protocol
# expect-key: backend.scheduler
# expect: scheduler address
name: bad
backend:
  type: dask
  scheduler: localhost
