# which backend was meant?
# expect-key: backend.scheduler
# expect: only for backend type 'dask'
name: bad
backend:
  type: local
  scheduler: tcp://10.0.0.5:8786
