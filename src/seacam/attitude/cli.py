"""``seacam attitude``: one module per verb; each defines ``register(app)``."""

from __future__ import annotations

import importlib
import importlib.util

import typer

app = typer.Typer(help="Camera attitude from the skyline and a Digital Surface Model (ch. 3).",
                  no_args_is_help=True)

_VERBS = (
    "seacam.attitude.cli_elements",   # skyline-elements
    "seacam.attitude.cli_horizon",    # horizon
    "seacam.attitude.cli_estimate",   # estimate
    "seacam.attitude.cli_calibrate",  # calibrate
)

for _name in _VERBS:
    if importlib.util.find_spec(_name) is not None:
        importlib.import_module(_name).register(app)
