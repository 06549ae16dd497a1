"""A ``crane-wind-sim record`` of a test's run, kept in step with the kit (CraneSim.record)."""

from __future__ import annotations

import signal
from collections.abc import Callable, Mapping, Sized
from pathlib import Path
from typing import Any, Protocol

from ..ros.launch import Launched
from .waiting import KitError

PACE_LAG = 40
"""Most messages a recorder the kit started may lag behind the kit on a topic (lockstep)."""
RECORD_MARK_TOPIC = '/crane_sim_test/record_start'
"""The kit's handshake with a recorder it starts (std_msgs/String, in the bag; see CraneSim.record)."""
RECORDER_NODE = 'crane_wind_sim_recorder'
"""The node name of ``crane-wind-sim record`` (crane_wind_sim.bag.record.NODE_NAME)."""


class Kit(Protocol):
    """What a Recording needs of the kit that started it (a CraneSim)."""

    @property
    def received(self) -> Mapping[str, Sized]:
        """The messages the kit received, by topic."""

    @property
    def options(self) -> Any:
        """The kit's options (its timeout)."""

    def wait_for(self, condition: Callable[[], bool], *, timeout: float | None = None,
                 what: str = 'a condition') -> None:
        """Spin until condition() holds; AssertionError if not within timeout s."""


class Recording:
    """A ``crane-wind-sim record`` of the run (see CraneSim.record)."""

    def __init__(self, sim: Kit, process: Launched, path: Path, topics: list[str]) -> None:
        """Wrap the recorder; CraneSim.record makes it."""
        self._sim = sim
        self.process = process
        self.path = path
        self.topics = topics
        self._marks: dict[str, int] = {}
        self._checked = 0
        self.stopped = False

    def mark(self) -> None:
        """Remember what the kit has received on its topics; stop() waits for the recorder to catch up."""
        self._marks = {t: len(r) for t, r in self._sim.received.items() if t in self.topics}

    def keep_pace(self) -> None:
        """Wait while the recorder is more than PACE_LAG messages behind the kit on a topic.

        Its subscriptions keep the last bag.record.SUBSCRIPTION_DEPTH messages: a lockstep run
        that outran it by more would lose messages from the bag. Its flush snapshots tell how far
        it is.
        """
        if not self._marks:
            return
        topic, mark = next(iter(self._marks.items()))
        sent = len(self._sim.received[topic]) - mark
        if sent - self._checked < PACE_LAG // 2:
            return
        self._checked = sent

        def close_enough() -> bool:
            self.process.check()
            return sent - self.recorded().get(topic, 0) <= PACE_LAG

        if not close_enough():
            self._sim.wait_for(close_enough, what=f'the recorder of {self.path} to keep up')

    def recorded(self) -> dict[str, int]:
        """Return the messages flushed per topic so far (the recorder's metadata snapshot)."""
        import yaml

        try:
            info = yaml.safe_load((self.path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
            return {x['topic_metadata']['name']: int(x['message_count']) for x in info['topics_with_message_count']}
        except (OSError, TypeError, KeyError, ValueError, yaml.YAMLError):
            return {}

    def stop(self, *, timeout: float | None = None) -> Path:
        """Wait until the recorder has flushed all the kit saw on its topics, stop it; return the bag.

        Raises:
            AssertionError: It did not catch up in time.
            KitError: It failed.
        """
        if self.stopped:
            return self.path
        sim = self._sim
        want = {t: len(sim.received[t]) - n for t, n in self._marks.items()}

        def caught_up() -> bool:
            got = self.recorded()
            return all(got.get(t, 0) >= n for t, n in want.items())

        self.process.check()
        try:
            sim.wait_for(caught_up, timeout=timeout or sim.options.timeout, what='the recorder to catch up')
        except AssertionError:
            got = self.recorded()
            behind = {t: f'{got.get(t, 0)} of {n}' for t, n in want.items() if got.get(t, 0) < n}
            msg = f'the recorder of {self.path} wrote only {behind} messages (its log: {self.process.log})'
            raise AssertionError(msg) from None
        self.stopped = True
        code = self.process.stop(signal.SIGINT)
        if code != 0:
            msg = f'the recorder exited with {code}:\n{self.process.output()[-4000:]}'
            raise KitError(msg)
        return self.path


