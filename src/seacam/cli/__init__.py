"""The ``seacam`` command line, the top floor: one module per group (``camera``, ``sim``,
``attitude``, ``search``) and the demo. Command modules only parse, call the library and
print; nothing below imports from here."""

from seacam.cli.main import app, main

__all__ = ["app", "main"]
