"""``seacam attitude``: one module per verb; each defines ``register(app)``."""

from __future__ import annotations

import typer

from seacam.cli.attitude import calibrate, elements, estimate, horizon

app = typer.Typer(help="Camera attitude from the skyline and a Digital Surface Model (ch. 3).",
                  no_args_is_help=True)

for _verb in (elements, horizon, estimate, calibrate):
    _verb.register(app)
