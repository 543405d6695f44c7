"""Faces wing: what users run and look at, over the learning wing: the command line (`cli`,
one module per command in `commands`), meshcat viewer (`viewer`), recorded rollouts
(`replay`), video (`video`), figures (`figures`), the demo (`demo`) and the benchmarks
(`bench`, `bench_train`)."""
