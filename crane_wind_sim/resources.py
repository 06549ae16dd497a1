"""Where the package's shared files (msg_config/, bags/) are: the source tree or the ROS share."""

from __future__ import annotations

from functools import cache
from pathlib import Path


@cache
def share_dir() -> Path:
    """Return the directory holding msg_config/ and bags/.

    A source checkout (the package beside msg_config/) wins; else the installed ament share
    directory share/crane_wind_sim.
    """
    here = Path(__file__).resolve().parent.parent
    if (here / 'msg_config').is_dir():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory('crane_wind_sim'))
    except Exception:  # noqa: BLE001 - not installed through ament: fall back to the prefix layout
        prefix = Path(__file__).resolve().parents[4]
        return prefix / 'share' / 'crane_wind_sim'


def share_path(*parts: str) -> Path:
    """Return a path under the share directory."""
    return share_dir().joinpath(*parts)
