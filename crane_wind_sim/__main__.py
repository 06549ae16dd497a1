"""`python -m crane_wind_sim`: the crane-wind-sim command."""

from __future__ import annotations

from .app.cli import main

raise SystemExit(main())
