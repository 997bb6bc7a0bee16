"""Sub-commands of the ``selfmotion`` CLI.

Each module here defines ``NAME`` (the sub-command), ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``. ``selfmotion.cli``
discovers them, so a new command is a new module and nothing else.
"""

__all__: list[str] = []
