"""The learning layer's commands, one module each, every one with its `register(subparsers,
common, parsers)` (the parser, as `guidewalk` documents it) and the `run` it sets; the options
that set a run's configuration are made from its fields (`config_options`)."""
