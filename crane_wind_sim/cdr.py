"""The outputs' CDR bytes, packed straight from a snapshot: the node's fast path.

interface.output_messages() says what each output holds; serialising those rosbags objects
costs about 25 microseconds a message in Python, more than the compiled tick itself. Every
output has a fixed layout once its frame ids are fixed: constant bytes (strings, sequence
lengths, zero covariances, padding) between runs of numbers. OutputEncoder works that layout
out once and then packs each message with one struct call per run. The bytes are those of
interface.serialize(interface.output_messages(...)[key]), byte for byte (test/test_cdr.py).
TfEncoder does the same for /tf and /tf_static (frames.py), with a stamp in every transform.

CDR as ROS 2 writes it: a 4-byte encapsulation header (little endian), then each field aligned
to its size counted from the end of that header; strings as a uint32 length (with the
terminating NUL), the bytes and the NUL; sequences as a uint32 count and their elements.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable, Sequence

from .core import JOINT_NAMES, Snapshot
from .interface import body_velocity

ENCAPSULATION = b'\x00\x01\x00\x00'
"""CDR, little endian, no options."""
_STAMP = struct.Struct('<iI')


class _Layout:
    """A message's bytes after the stamp: constant runs and runs of doubles, with the CDR offset."""

    def __init__(self, *, stamped: bool) -> None:
        self.stamped = stamped
        self._offset = 8 if stamped else 0
        self._const = bytearray()
        self.consts: list[bytes] = []
        """The constant bytes before each run of doubles, and (last) after the last run."""
        self.runs: list[struct.Struct] = []

    def _pad(self, size: int) -> None:
        k = -self._offset % size
        self._const += bytes(k)
        self._offset += k

    def _put(self, data: bytes) -> None:
        self._const += data
        self._offset += len(data)

    def uint32(self, value: int) -> _Layout:
        self._pad(4)
        self._put(struct.pack('<I', value))
        return self

    def string(self, text: str) -> _Layout:
        data = text.encode() + b'\x00'
        self.uint32(len(data))
        self._put(data)
        return self

    def strings(self, texts: Iterable[str]) -> _Layout:
        texts = list(texts)
        self.uint32(len(texts))
        for text in texts:
            self.string(text)
        return self

    def zeros(self, n: int) -> _Layout:
        """N doubles that are always 0.0."""
        self._pad(8)
        self._put(bytes(8 * n))
        return self

    def doubles(self, n: int) -> _Layout:
        """A run of n doubles given at each encoding."""
        return self._run(struct.Struct(f'<{n}d'), 8)

    def time(self) -> _Layout:
        """A builtin_interfaces/Time given at each encoding, as (sec, nanosec)."""
        return self._run(_STAMP, 4)

    def _run(self, run: struct.Struct, align: int) -> _Layout:
        self._pad(align)
        self.consts.append(bytes(self._const))
        self._const = bytearray()
        self.runs.append(run)
        self._offset += run.size
        return self

    def encoder(self) -> Callable[[int, tuple[tuple[float, ...], ...]], bytes]:
        """Return encode(time_ns, runs) -> the message's CDR bytes."""
        consts = [*self.consts, bytes(self._const)]
        consts[0] = ENCAPSULATION + consts[0] if not self.stamped else consts[0]
        runs = self.runs
        stamped = self.stamped
        pairs = list(zip(consts, runs, strict=False))
        tail = consts[-1]

        def encode(time_ns: int, values: tuple[tuple[float, ...], ...]) -> bytes:
            parts = [ENCAPSULATION + _STAMP.pack(*divmod(time_ns, 1_000_000_000))] if stamped else []
            for (const, run), v in zip(pairs, values, strict=True):
                parts.append(const)
                parts.append(run.pack(*v))
            parts.append(tail)
            return b''.join(parts)

        return encode


def _header(frame_id: str) -> _Layout:
    return _Layout(stamped=True).string(frame_id)


class OutputEncoder:
    """The outputs' CDR bytes for fixed frame ids (see the module doc)."""

    def __init__(self, *, frame_id: str = 'world', load_frame_id: str = 'load') -> None:
        """Work out every output's layout for these frame ids."""
        self.frame_id = frame_id
        self.load_frame_id = load_frame_id
        vector = _header(frame_id).doubles(3).encoder()
        wrench = _header(frame_id).doubles(3).zeros(3).encoder()
        self._encoders = {
            'pose': _header(frame_id).doubles(7).encoder(),
            'odom': _header(frame_id).string(load_frame_id).doubles(7).zeros(36).doubles(6).zeros(36).encoder(),
            'bryant_angles': vector,
            'tension': wrench,
            'joint_states': _header('').strings(JOINT_NAMES)
            .uint32(4).doubles(4).uint32(4).doubles(4).uint32(4).doubles(4).encoder(),
            'boom_tip': vector,
            'wind': vector,
            'wind_force': wrench,
            'effective_area': _Layout(stamped=False).doubles(1).encoder(),
        }

    def encode(self, snap: Snapshot, key: str) -> bytes:
        """Return the CDR bytes of output key (an interface.OUTPUTS key) for a snapshot."""
        t = snap.time_ns
        if key in ('pose', 'odom'):
            w, x, y, z = snap.orientation
            pose = (*snap.position, x, y, z, w)
            if key == 'pose':
                return self._encoders[key](t, (pose,))
            return self._encoders[key](t, (pose, (*body_velocity(snap), *snap.angular_velocity)))
        if key == 'joint_states':
            effort = (0.0, 0.0, 0.0, snap.tension)
            return self._encoders[key](t, (snap.joint_positions, snap.joint_velocities, effort))
        if key == 'effective_area':
            return self._encoders[key](t, ((snap.effective_area,),))
        return self._encoders[key](t, (_VECTORS[key](snap),))


_VECTORS: dict[str, Callable[[Snapshot], tuple[float, ...]]] = {
    'bryant_angles': lambda s: s.bryant_angles,
    'tension': lambda s: s.rope_force,
    'boom_tip': lambda s: s.boom_tip,
    'wind': lambda s: s.wind,
    'wind_force': lambda s: s.wind_force,
}


class TfEncoder:
    """The CDR bytes of a tf2_msgs/msg/TFMessage whose frames are fixed: only stamps and poses change.

    The bytes are those of interface.serialize(frames.tf_message(...)), byte for byte
    (test/test_cdr.py).
    """

    def __init__(self, frames: Sequence[tuple[str, str]]) -> None:
        """Work out the layout of a TFMessage of these (parent frame, child frame) pairs, in order."""
        self.frames = tuple(frames)
        layout = _Layout(stamped=False).uint32(len(self.frames))
        for parent, child in self.frames:
            layout.time().string(parent).string(child).doubles(7)
        self._encode = layout.encoder()

    def encode(self, time_ns: int, transforms: Sequence[tuple[float, ...]]) -> bytes:
        """Return the message's bytes: each transform stamped time_ns, one (x, y, z, qx, qy, qz, qw) a frame."""
        stamp = divmod(time_ns, 1_000_000_000)
        if len(transforms) != len(self.frames):
            msg = f'{len(transforms)} transforms for {len(self.frames)} frames'
            raise ValueError(msg)
        values: list[tuple[float, ...]] = []
        for t in transforms:
            values += (stamp, t)
        return self._encode(0, tuple(values))
