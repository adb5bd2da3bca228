"""``seacam sim``: one module per scene kind; each defines ``register(app)``."""

from __future__ import annotations

import importlib
import importlib.util

import typer

app = typer.Typer(help="Render test photos with exact ground truth.", no_args_is_help=True)

_VERBS = ("seacam.sim.cli_skyline",)  # skyline; later issues add sea scenes

for _name in _VERBS:
    if importlib.util.find_spec(_name) is not None:
        importlib.import_module(_name).register(app)
