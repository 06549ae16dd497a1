"""The outputs' CDR bytes, packed straight from the kernel's records: the node's fast path.

interface.OUTPUTS holds each output's layout: constant bytes (strings, sequence lengths, zero
covariances, padding) between runs of numbers, each number a field of the TICK record
(core/snapshot.py). Serialising rosbags objects costs about 25 microseconds a message in Python,
more than the compiled tick itself, so OutputEncoder works each layout out once for fixed frame
ids, and three drivers pack it: encode() one message of a Snapshot, pack_rows() one output for a
block of records (offline), RowPacker the outputs of one record into buffers that are kept, in
one compiled call (the node's ticks). The bytes are rosbags' serialisation of the messages written
field by field (test/test_cdr.py, against test/reference_outputs.py). TfEncoder does the same for
/tf and /tf_static (frames.py), with a stamp in every transform.
CDR as ROS 2 writes it: a 4-byte encapsulation header (little endian), then each field aligned
to its size counted from the end of that header; strings as a uint32 length (with the
terminating NUL), the bytes and the NUL; sequences as a uint32 count and their elements.
"""

from __future__ import annotations

import functools
import math
import struct
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from ..core import Snapshot
from ..core.jit import jit
from ..core.rotation import quat_to_matrix, to_body
from ..core.snapshot import FLOAT_OFFSET, empty_records, records
from ..stamps import NS_PER_S, split
from .interface import HOOK_OUTPUTS, INPUTS, OUTPUTS, STABILITY_OUTPUTS, TYPESTORE, ZERO, Output, Part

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

    def constants(self, values: Sequence[float]) -> _Layout:
        """Doubles that are always these values."""
        self._pad(8)
        self._put(struct.pack(f'<{len(values)}d', *values))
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

    def template(self) -> tuple[bytes, list[int]]:
        """Return the message's bytes with every run 0, and the byte offset of each run in them.

        The bytes start with the encapsulation header and, if stamped, the stamp (0).
        """
        parts = [ENCAPSULATION, bytes(8) if self.stamped else b'']
        offsets = []
        size = len(ENCAPSULATION) + (8 if self.stamped else 0)
        for const, run in zip(self.consts, self.runs, strict=True):
            parts += [const, bytes(run.size)]
            offsets.append(size + len(const))
            size += len(const) + run.size
        parts.append(bytes(self._const))
        return b''.join(parts), offsets

    def encoder(self) -> Callable[[int, tuple[tuple[float, ...], ...]], bytes]:
        """Return encode(time_ns, runs) -> the message's CDR bytes."""
        consts = [*self.consts, bytes(self._const)]
        consts[0] = ENCAPSULATION + consts[0] if not self.stamped else consts[0]
        runs = self.runs
        stamped = self.stamped
        pairs = list(zip(consts, runs, strict=False))
        tail = consts[-1]

        def encode(time_ns: int, values: tuple[tuple[float, ...], ...]) -> bytes:
            parts = [ENCAPSULATION + _STAMP.pack(*split(time_ns))] if stamped else []
            for (const, run), v in zip(pairs, values, strict=True):
                parts.append(const)
                parts.append(run.pack(*v))
            parts.append(tail)
            return b''.join(parts)

        return encode

    def dtype(self) -> np.dtype:
        """Return the message as a numpy structured dtype: constant runs (void) and runs of doubles."""
        consts = [*self.consts, bytes(self._const)]
        fields: list[tuple[Any, ...]] = [('encapsulation', 'V4')]
        if self.stamped:
            fields += [('sec', '<i4'), ('nanosec', '<u4')]
        for i, run in enumerate(self.runs):
            if consts[i]:
                fields.append((f'c{i}', f'V{len(consts[i])}'))
            fields.append((f'r{i}', '<f8', (run.size // 8,)))
        if consts[-1]:
            fields.append(('tail', f'V{len(consts[-1])}'))
        return np.dtype(fields)

    def packer(self) -> Callable[[np.ndarray, Sequence[np.ndarray]], np.ndarray]:
        """Return pack(times_ns, runs) -> (n,) structured array of the n messages' CDR bytes.

        runs[i] is (n, len of run i); the bytes of row k are encode(times_ns[k], row k of the runs).
        """
        dtype = self.dtype()
        consts = [*self.consts, bytes(self._const)]
        stamped = self.stamped
        n_runs = len(self.runs)

        def pack(times_ns: np.ndarray, runs: Sequence[np.ndarray]) -> np.ndarray:
            out = np.empty(len(times_ns), dtype=dtype)
            out['encapsulation'] = np.void(ENCAPSULATION)
            if stamped:
                sec, nanosec = np.divmod(np.asarray(times_ns, dtype=np.int64), NS_PER_S)
                out['sec'] = sec
                out['nanosec'] = nanosec
            for i in range(n_runs):
                if consts[i]:
                    out[f'c{i}'] = np.void(consts[i])
                out[f'r{i}'] = runs[i]
            if consts[-1]:
                out['tail'] = np.void(consts[-1])
            return out

        return pack


def _header(frame_id: str) -> _Layout:
    return _Layout(stamped=True).string(frame_id)


NO_COLUMN = -1
"""In row columns: a number that is always 0.0."""
HALF_SLEW_SIN, HALF_SLEW_COS = -2, -3
"""In TF_ROW_COLUMNS: sin and cos of half the slew angle (the boom tip frame's yaw, frames.yaw)."""
MINUS_HALF_SLEW_SIN = -4
"""In TF_HOOK_ROW_COLUMNS: -sin of half the slew angle (the hook block's rotation in the boom tip's frame)."""
HOOK_FROM_TIP = (-5, -6, -7)
"""In TF_HOOK_ROW_COLUMNS: the hook block's position in the boom tip's frame, R_z(-slew) (hook - tip)."""
LOAD_FROM_HOOK = (-8, -9, -10)
"""In TF_HOOK_ROW_COLUMNS: the load's position from the hook block (world axes), position - hook."""


def _columns(run: tuple[Any, ...]) -> tuple[int, ...]:
    """Return the float columns of a record that a run of doubles (interface.Part) takes, NO_COLUMN for a zero."""
    out: list[int] = []
    for column in run:
        if isinstance(column, str):
            first, n = FLOAT_OFFSET[column]
            out += range(first, first + n)
        elif isinstance(column, tuple):
            field, i = column
            out.append(FLOAT_OFFSET[field][0] + i)
        elif column == ZERO:
            out.append(NO_COLUMN)
        else:
            msg = f'not a column of a run of doubles: {column!r}'
            raise ValueError(msg)
    return tuple(out)


def row_columns(output: Output) -> tuple[tuple[int, ...], ...]:
    """Return the record columns of each run of doubles of an output."""
    return tuple(_columns(p.arg) for p in output.layout if p.kind in ('doubles', 'sequence'))


def layout(output: Output, *, frame_id: str, load_frame_id: str) -> _Layout:
    """Return the CDR layout of an output (interface.OUTPUTS) for these frame ids."""
    frames = {'frame_id': frame_id, 'load_frame_id': load_frame_id, '': ''}
    parts: tuple[Part, ...] = output.layout
    out = _Layout(stamped=bool(parts) and parts[0].kind == 'header')
    for part in parts:
        if part.kind in ('header', 'string'):
            out.string(frames[part.arg])
        elif part.kind == 'strings':
            out.strings(part.arg)
        elif part.kind == 'uint32':
            for value in part.arg:
                out.uint32(value)
        elif part.kind == 'doubles':
            out.doubles(len(_columns(part.arg)))
        elif part.kind == 'sequence':
            n = len(_columns(part.arg))
            out.uint32(n).doubles(n)
        elif part.kind == 'zeros':
            out.zeros(part.arg)
        elif part.kind == 'constants':
            out.constants(part.arg)
        else:
            msg = f'{output.name}: unknown layout part {part.kind!r}'
            raise ValueError(msg)
    return out


_ALL_OUTPUTS = {**OUTPUTS, **STABILITY_OUTPUTS, **HOOK_OUTPUTS}
ROW_COLUMNS: dict[str, tuple[tuple[int, ...], ...]] = {key: row_columns(o) for key, o in _ALL_OUTPUTS.items()}
"""Which record column (core/snapshot.py) fills each number of each run of doubles of an output."""


def record_of(snap: Snapshot) -> np.ndarray:
    """Return the record (a float row) of a snapshot: its fields by name, the body-frame velocity from them."""
    row = empty_records(1)[0]
    rec = records(row)
    for name in Snapshot._fields[1:]:
        rec[name] = getattr(snap, name)
    rec['body_velocity'] = to_body(quat_to_matrix(snap.orientation), *snap.velocity)
    return row


class OutputEncoder:
    """The outputs' CDR bytes for fixed frame ids (see the module doc)."""

    def __init__(self, *, frame_id: str = 'world', load_frame_id: str = 'load') -> None:
        """Work out every output's layout for these frame ids."""
        self.frame_id = frame_id
        self.load_frame_id = load_frame_id
        self._layouts = {key: layout(o, frame_id=frame_id, load_frame_id=load_frame_id)
                         for key, o in _ALL_OUTPUTS.items()}
        self._packers = {key: lo.packer() for key, lo in self._layouts.items()}
        self._encoders = {key: lo.encoder() for key, lo in self._layouts.items()}
        self._last: tuple[Snapshot | None, list[float]] = (None, [])

    def encode(self, snap: Snapshot, key: str) -> bytes:
        """Return the CDR bytes of output key (an interface.OUTPUTS key) for a snapshot."""
        if snap is not self._last[0]:  # the outputs of one snapshot share its record
            self._last = (snap, record_of(snap).tolist())
        row = self._last[1]
        runs = tuple(tuple(0.0 if c == NO_COLUMN else row[c] for c in cols) for cols in ROW_COLUMNS[key])
        return self._encoders[key](snap.time_ns, runs)

    def pack_rows(self, key: str, times_ns: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Return the CDR bytes of output key for records (Simulation.advance's rows), one message a row.

        Row k's bytes are encode() of the snapshot of rows[k] at times_ns[k], byte for byte.
        """
        runs = []
        for cols in ROW_COLUMNS[key]:
            taken = rows[:, [max(c, 0) for c in cols]]
            for i, c in enumerate(cols):
                if c == NO_COLUMN:
                    taken[:, i] = 0.0
            runs.append(taken)
        return self._packers[key](times_ns, runs)

    def row_packer(self, keys: Sequence[str], *more: tuple[_Layout, tuple[tuple[int, ...], ...]]) -> RowPacker:
        """Return a RowPacker of these outputs (interface.OUTPUTS keys), in this order, then of more.

        more: further messages, a layout and its row columns each (TfEncoder.row_layout).
        """
        return RowPacker([*((self._layouts[key], ROW_COLUMNS[key]) for key in keys), *more])

    def messages(self, snap: Snapshot) -> dict[str, Any]:
        """Return every output of a snapshot as a rosbags message object (its CDR bytes read back)."""
        return {key: TYPESTORE.deserialize_cdr(self.encode(snap, key), o.msgtype) for key, o in OUTPUTS.items()}


def output_messages(snap: Snapshot, *, frame_id: str = 'world', load_frame_id: str = 'load') -> dict[str, Any]:
    """Return the output messages of a snapshot, keyed as OUTPUTS, stamped with its sim time (rosbags objects)."""
    return _encoder(frame_id, load_frame_id).messages(snap)


@functools.lru_cache(maxsize=16)
def _encoder(frame_id: str, load_frame_id: str) -> OutputEncoder:
    """Return the OutputEncoder of these frame ids, made once."""
    return OutputEncoder(frame_id=frame_id, load_frame_id=load_frame_id)


_SLEW = FLOAT_OFFSET['joint_positions'][0]
_TIP = FLOAT_OFFSET['boom_tip'][0]
_HOOK = FLOAT_OFFSET['hook_position'][0]
_LOAD = FLOAT_OFFSET['position'][0]
TF_ROW_COLUMNS: tuple[tuple[int, ...], ...] = (
    (), (*_columns(('boom_tip',)), NO_COLUMN, NO_COLUMN, HALF_SLEW_SIN, HALF_SLEW_COS),
    (), ROW_COLUMNS['pose'][0],
)
"""frames.dynamic_transforms in row columns: per transform its stamp (no column), then its numbers."""
TF_HOOK_ROW_COLUMNS: tuple[tuple[int, ...], ...] = (
    *TF_ROW_COLUMNS[:2],
    (), (*HOOK_FROM_TIP, NO_COLUMN, NO_COLUMN, MINUS_HALF_SLEW_SIN, HALF_SLEW_COS),
    (), (*LOAD_FROM_HOOK, *ROW_COLUMNS['pose'][0][3:]),
)
"""frames.dynamic_transforms with a hook block (its hook_position given) in row columns: the boom tip,
the hook block in the tip's frame, the load from the hook block; [2:] without the boom tip."""


@jit
def _scatter(row: np.ndarray, sec: int, nanosec: int, f64: np.ndarray, u32: np.ndarray, moves: np.ndarray,
             stamps: np.ndarray) -> None:
    """f64[moves[0, i]] = row[moves[1, i]] for each i; the stamp (sec, nanosec) at each u32 index of stamps.

    A column HALF_SLEW_SIN, HALF_SLEW_COS or MINUS_HALF_SLEW_SIN is that of half the row's slew angle
    (frames.yaw); HOOK_FROM_TIP and LOAD_FROM_HOOK are frames.dynamic_transforms' differences.
    """
    for i in range(moves.shape[1]):
        c = moves[1, i]
        if c >= 0:
            f64[moves[0, i]] = row[c]
        elif c == HALF_SLEW_SIN:
            f64[moves[0, i]] = math.sin(0.5 * row[_SLEW])
        elif c == HALF_SLEW_COS:
            f64[moves[0, i]] = math.cos(0.5 * row[_SLEW])
        elif c == MINUS_HALF_SLEW_SIN:
            f64[moves[0, i]] = -math.sin(0.5 * row[_SLEW])
        elif c >= HOOK_FROM_TIP[2]:
            dx, dy = row[_HOOK] - row[_TIP], row[_HOOK + 1] - row[_TIP + 1]
            slew = row[_SLEW]
            if c == HOOK_FROM_TIP[0]:
                f64[moves[0, i]] = math.cos(slew) * dx + math.sin(slew) * dy
            elif c == HOOK_FROM_TIP[1]:
                f64[moves[0, i]] = -math.sin(slew) * dx + math.cos(slew) * dy
            else:
                f64[moves[0, i]] = row[_HOOK + 2] - row[_TIP + 2]
        else:
            k = LOAD_FROM_HOOK[0] - c
            f64[moves[0, i]] = row[_LOAD + k] - row[_HOOK + k]
    for i in range(stamps.size):
        u32[stamps[i]] = sec
        u32[stamps[i] + 1] = nanosec


class RowPacker:
    """The CDR bytes of several outputs, packed from a snapshot row into buffers that are kept.

    The node's per-tick path: pack(time_ns, row) writes every message in one compiled call
    (only the stamps and the numbers change; the rest of each message is written once), into
    one bytearray a message, which an rclpy publisher takes as it is (Publisher.publish_raw
    copies it). The bytes are those of OutputEncoder.encode, byte for byte (test/test_cdr.py).
    """

    def __init__(self, layouts: Sequence[tuple[_Layout, tuple[tuple[int, ...], ...]]]) -> None:
        """Lay the messages out: each a layout and, per run, the row's columns that fill it (a time: none)."""
        regions, moves, stamps = [], [], []
        size = 0
        for layout, columns in layouts:
            size += -(size + 4) % 8  # each message at 4 mod 8: its doubles are then 8-aligned (CDR aligns from byte 4)
            template, offsets = layout.template()
            regions.append((size, template))
            if layout.stamped:
                stamps.append((size + 4) // 4)
            for offset, run, cols in zip(offsets, layout.runs, columns, strict=True):
                if run is _STAMP:  # a builtin_interfaces/Time inside the message
                    stamps.append((size + offset) // 4)
                    continue
                if (size + offset) % 8:
                    msg = f'a run of doubles at byte {offset} of a message is not 8-aligned'
                    raise ValueError(msg)
                for i, c in enumerate(cols):
                    if c != NO_COLUMN:
                        moves.append(((size + offset) // 8 + i, c))
            size += len(template)
        self._buffer = np.zeros(-(-size // 8), dtype=np.float64)
        raw = self._buffer.view(np.uint8)
        for start, template in regions:
            raw[start:start + len(template)] = np.frombuffer(template, dtype=np.uint8)
        self._u32 = self._buffer.view(np.uint32)
        self._moves = np.array(moves, dtype=np.int64).T.copy() if moves else np.zeros((2, 0), dtype=np.int64)
        self._stamps = np.array(stamps, dtype=np.int64)
        view = memoryview(raw.data)
        self._views = [view[start:start + len(template)] for start, template in regions]
        self.messages = [bytearray(template) for _, template in regions]
        """The messages' bytes after the last pack(), one bytearray an output, in the order given."""

    def pack(self, time_ns: int, row: np.ndarray) -> list[bytearray]:
        """Write the messages of a snapshot row at time_ns into self.messages; return them."""
        sec, nanosec = split(time_ns)
        _scatter(row, sec, nanosec, self._buffer, self._u32, self._moves, self._stamps)
        for message, view in zip(self.messages, self._views):
            message[:] = view
        return self.messages

class ClockPacker:
    """The CDR bytes of rosgraph_msgs/msg/Clock, packed into one bytearray that is kept (as RowPacker's)."""

    def __init__(self) -> None:
        """Start with the time 0."""
        self.message = bytearray(ENCAPSULATION + _STAMP.pack(0, 0))

    def pack(self, time_ns: int) -> bytearray:
        """Write the clock at time_ns into self.message; return it."""
        _STAMP.pack_into(self.message, len(ENCAPSULATION), *split(time_ns))
        return self.message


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
        self._layout = layout
        self._encode = layout.encoder()

    def row_layout(
        self, columns: tuple[tuple[int, ...], ...] = TF_ROW_COLUMNS,
    ) -> tuple[_Layout, tuple[tuple[int, ...], ...]]:
        """Return the layout and row columns (RowPacker) of /tf as frames.dynamic_transforms makes it.

        The frames must be frames.Frames.dynamic(): the boom tip (at the tip, turned by the slew
        about z), then the load (its pose); columns TF_ROW_COLUMNS[2:] go with the load's alone,
        TF_HOOK_ROW_COLUMNS (or its [2:]) with Frames.dynamic(hook=True).
        """
        if len(self.frames) != len(columns) // 2:
            msg = f'{len(self.frames)} frames for the {len(columns) // 2} of the row columns'
            raise ValueError(msg)
        return self._layout, columns

    def encode(self, time_ns: int, transforms: Sequence[tuple[float, ...]]) -> bytes:
        """Return the message's bytes: each transform stamped time_ns, one (x, y, z, qx, qy, qz, qw) a frame."""
        stamp = split(time_ns)
        if len(transforms) != len(self.frames):
            msg = f'{len(transforms)} transforms for {len(self.frames)} frames'
            raise ValueError(msg)
        values: list[tuple[float, ...]] = []
        for t in transforms:
            values += (stamp, t)
        return self._encode(0, tuple(values))


class InputEncoder:
    """The inputs' CDR bytes, byte for byte rosbags' serialize_cdr (test/test_cdr.py), for simulate's input log.

    wind/speed, wind/velocity and joint_commands are packed from layouts worked out once per frame
    id, joint names and array lengths (the double arrays copied as their bytes); anything else
    (~/commands, arrays that are not float64) goes to rosbags.
    """

    def __init__(self) -> None:
        """Start with no layouts."""
        from .interface import TYPESTORE

        self._typestore = TYPESTORE
        self._layouts: dict[tuple[Any, ...], tuple[bytes, ...]] = {}

    def _consts(self, key: tuple[Any, ...], build: Callable[[], _Layout]) -> tuple[bytes, ...]:
        """Return the constant runs of a layout (built on first use): before each run of doubles, then the tail."""
        consts = self._layouts.get(key)
        if consts is None:
            layout = build()
            consts = self._layouts[key] = (*layout.consts, bytes(layout._const))  # noqa: SLF001 - the layout's own module
        return consts

    def encode(self, key: str, msg: Any) -> bytes:
        """Return the CDR bytes of an input message on INPUTS key."""
        if key == 'wind_speed':
            return ENCAPSULATION + _DOUBLE.pack(msg.data)
        if key == 'wind_velocity':
            frame = msg.header.frame_id
            c = self._consts(('v', frame), lambda: _header(frame).doubles(3))
            v = msg.vector
            return b''.join((ENCAPSULATION, _STAMP.pack(msg.header.stamp.sec, msg.header.stamp.nanosec),
                             c[0], _VECTOR.pack(v.x, v.y, v.z), c[1]))
        if key == 'joint_commands':
            arrays = (msg.position, msg.velocity, msg.effort)
            if all(isinstance(a, np.ndarray) and a.dtype == _F8 and a.ndim == 1 for a in arrays):
                frame, names = msg.header.frame_id, tuple(msg.name)
                lengths = tuple(a.size for a in arrays)

                def build() -> _Layout:
                    layout = _header(frame).strings(names)
                    for n in lengths:
                        layout.uint32(n)
                        if n:
                            layout.doubles(n)
                    return layout

                c = self._consts(('j', frame, names, lengths), build)
                parts = [ENCAPSULATION, _STAMP.pack(msg.header.stamp.sec, msg.header.stamp.nanosec)]
                i = 0
                for a in arrays:
                    if a.size:
                        parts.append(c[i])
                        parts.append(a.tobytes())
                        i += 1
                parts.append(b''.join(c[i:]))
                return b''.join(parts)
        return bytes(self._typestore.serialize_cdr(msg, INPUTS[key].msgtype))


_DOUBLE = struct.Struct('<d')
_VECTOR = struct.Struct('<3d')
_F8 = np.dtype('<f8')
