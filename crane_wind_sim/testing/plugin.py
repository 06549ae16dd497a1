"""The pytest plugin: the crane_sim marker and the fixtures crane_sim, crane_sim_factory, crane_sim_domain."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from ..ros.launch import isolated_domain
from .simulator import CraneSim, SimOptions
from .waiting import KitError


def pytest_configure(config: pytest.Config) -> None:
    """Register the crane_sim marker."""
    config.addinivalue_line('markers', 'crane_sim(**options): options of the crane_sim fixture (SimOptions)')


@pytest.fixture
def crane_sim_domain() -> Iterator[int]:
    """Yield a ROS domain id of the test's own, set as ROS_DOMAIN_ID (isolated_domain())."""
    with isolated_domain() as domain:
        yield domain


@pytest.fixture
def crane_sim_factory(crane_sim_domain: int, tmp_path: Path) -> Iterator[Callable[..., CraneSim]]:
    """Yield start(**options) -> CraneSim (SimOptions keywords).

    One after another: starting one closes the one before (its processes share the domain);
    the last is closed at the test's end.
    """
    started: list[CraneSim] = []

    def start(**options: Any) -> CraneSim:
        for sim in started:
            sim.close()
        log_dir = tmp_path / f'crane_sim-{len(started)}'
        sim = CraneSim(SimOptions(**options), domain_id=crane_sim_domain, log_dir=log_dir)
        started.append(sim)
        return sim

    yield start
    errors = []
    for sim in reversed(started):
        try:
            sim.close()
        except KitError as exc:
            errors.append(str(exc))
    if errors:
        raise KitError('; '.join(errors))


@pytest.fixture
def crane_sim(request: pytest.FixtureRequest, crane_sim_factory: Callable[..., CraneSim]) -> CraneSim:
    """Return a running simulator; options from @pytest.mark.crane_sim(**options)."""
    marker = request.node.get_closest_marker('crane_sim')
    options = dict(marker.kwargs) if marker is not None else {}
    return crane_sim_factory(**options)
