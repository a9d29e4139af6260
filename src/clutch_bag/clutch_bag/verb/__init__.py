"""The ``inspect`` verbs: one module each, with ``add_arguments(parser)`` and ``main(*, args)``
returning the exit code. Each only translates arguments into one library call."""
