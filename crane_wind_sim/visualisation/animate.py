"""Animations of a run: the crane, the rope, the load and the wind, drawn from a bag's outputs.

Each frame is the markers of the state at its sim time (markers.marker_array: the same geometry,
colours and labels that RViz and Foxglove show), drawn in 3D with matplotlib: the slew base, the
turret and jib, the rope (red while slack), the box at its pose, and the wind arrow in the colour
of the paper's band of the wind at the load (core.safety: green, yellow, orange, red), with the sim
time, the tension and the wind label written beside. Frames are taken every speed / fps of sim time
from the first load pose to the last, each showing the last output at or before its time.

A GIF needs matplotlib and Pillow alone (Pillow is a dependency of matplotlib); it stores frame
durations in steps of 10 ms, so 1000 / fps is rounded to them. An MP4 needs ffmpeg on the PATH
(matplotlib's animation.ffmpeg_path); without it, check_output says so before anything is read.

The state comes from the outputs load/pose, crane/boom_tip, joint_states (positions; the winch
effort is the tension) and load/wind; the load's size, hook point and the jib pivot from the
parameters recorded in the bag (custom_data), the defaults when it has none.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .. import config, stamps
from ..bag import BagError, read_custom_data, read_messages
from ..bag.keys import PARAMS_KEY
from ..core import ParameterError, Snapshot
from ..core.rotation import quat_to_matrix
from ..errors import AnimationError
from ..messages import markers
from ..messages.interface import OUTPUTS, TYPESTORE, resolve

FORMATS = ('.gif', '.mp4')
DEFAULT_FPS = 10.0
MAX_FPS = 50.0
"""GIF frames last at least 20 ms in most viewers."""
SIZE_PX = (640, 480)
"""Width and height of a frame, pixels."""
GIF_COLOURS = 128
"""Colours of a GIF frame's palette."""

_M: Any = TYPESTORE.types['visualization_msgs/msg/Marker']
_NEEDED = ('pose', 'boom_tip', 'joint_states', 'wind')


class Animation(NamedTuple):
    """What was written."""

    path: Path
    frames: int
    frame_s: float
    """Sim time between frames, s (speed / fps)."""
    fps: float


def check_output(path: str | Path, *, speed: float = 1.0, fps: float = DEFAULT_FPS) -> str:
    """Return the format of an animation file ('gif' or 'mp4') if it can be written here.

    Raises:
        AnimationError: Another suffix, or an MP4 without ffmpeg.
        ParameterError: speed or fps is not positive (fps at most MAX_FPS).
    """
    if not (math.isfinite(speed) and speed > 0.0):
        msg = f'--speed must be a positive number of sim seconds per second, got {speed!r}'
        raise ParameterError(msg)
    if not (math.isfinite(fps) and 0.0 < fps <= MAX_FPS):
        msg = f'--fps must be in (0, {MAX_FPS:g}] frames per second, got {fps!r}'
        raise ParameterError(msg)
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        msg = f'{path}: an animation must end in .gif or .mp4, got {suffix or "no suffix"!r}'
        raise AnimationError(msg)
    if suffix == '.mp4':
        from matplotlib import animation, rcParams

        if not animation.writers.is_available('ffmpeg'):
            msg = (
                f'{path}: an MP4 needs ffmpeg, and {rcParams["animation.ffmpeg_path"]!r} is not on the PATH '
                '(install ffmpeg, or write a .gif, which needs nothing more)'
            )
            raise AnimationError(msg)
    return suffix[1:]


# The states ---------------------------------------------------------------------------------


def bag_values(bag: Path) -> tuple[dict[str, Any], bool]:
    """Return the parameters recorded in a bag (the defaults under them), and whether there were any.

    Raises:
        BagError: The recorded parameters are not a valid parameter file.
    """
    recorded = read_custom_data(bag).get(PARAMS_KEY) if bag.is_dir() else None
    if recorded is None:
        return config.defaults(), False
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'recorded.yaml'
        path.write_text(recorded, encoding='utf-8')
        try:
            return config.resolve([path]), True
        except ParameterError as err:
            msg = f'{bag}: recorded parameters (custom_data {PARAMS_KEY!r}): {str(err).removeprefix(f"{path}: ")}'
            raise BagError(msg) from None


def _stamp(msg: Any) -> int:
    return stamps.stamp_ns(msg.header.stamp)


class _Series(NamedTuple):
    times: np.ndarray
    """ns, increasing."""
    rows: np.ndarray


def _read(bag: Path) -> dict[str, _Series]:
    topics = {resolve(OUTPUTS[k].name): OUTPUTS[k].msgtype for k in _NEEDED}
    keys = {resolve(OUTPUTS[k].name): k for k in _NEEDED}
    rows: dict[str, list[tuple[int, list[float]]]] = {k: [] for k in _NEEDED}
    for m in read_messages(bag, topics=topics):
        key, msg = keys[m.topic], m.msg
        if key == 'pose':
            p, q = msg.pose.position, msg.pose.orientation
            row = [p.x, p.y, p.z, q.w, q.x, q.y, q.z]
        elif key == 'boom_tip':
            row = [msg.point.x, msg.point.y, msg.point.z]
        elif key == 'joint_states':
            pos, effort = list(msg.position), list(msg.effort)
            if len(pos) < 4 or len(effort) < 4:
                continue
            row = [*pos[:4], effort[3]]
        else:
            row = [msg.vector.x, msg.vector.y, msg.vector.z]
        rows[key].append((_stamp(msg), row))
    missing = [resolve(OUTPUTS[k].name) for k in _NEEDED if not rows[k]]
    if missing:
        msg = f'{bag}: no messages on {", ".join(missing)}: nothing to animate'
        raise BagError(msg)
    out = {}
    for k, r in rows.items():
        r.sort(key=lambda x: x[0])
        out[k] = _Series(np.array([t for t, _ in r], dtype=np.int64), np.array([v for _, v in r], dtype=np.float64))
    return out


def frame_times(first_ns: int, last_ns: int, *, speed: float, fps: float) -> np.ndarray:
    """Return the sim times of the frames, ns: from first_ns every speed / fps s while not after last_ns."""
    step = speed / fps * 1e9
    count = math.floor((last_ns - first_ns) / step + 1e-9) + 1
    return first_ns + np.round(np.arange(count) * step).astype(np.int64)


def _at(series: _Series, times: np.ndarray) -> np.ndarray:
    """Return the rows of the last samples at or before times (the first sample before it starts)."""
    i = np.searchsorted(series.times, times, side='right') - 1
    return series.rows[np.clip(i, 0, len(series.times) - 1)]


def states(bag: Path, values: dict[str, Any], times: np.ndarray | None = None, *, speed: float = 1.0,
           fps: float = DEFAULT_FPS) -> list[Snapshot]:
    """Return the states shown at the frame times (frame_times of the load poses unless given).

    A state holds what the markers draw; the rest of a Snapshot (velocities, forces) is zero.

    Raises:
        BagError: The bag cannot be read or lacks an output the drawing needs.
        ParameterError: The recorded parameters are invalid.
    """
    s = _read(bag)
    if times is None:
        times = frame_times(int(s['pose'].times[0]), int(s['pose'].times[-1]), speed=speed, fps=fps)
    hook_b: tuple[float, ...] = config.to_sim_params(values).load.hook_offset  # type: ignore[assignment]  # set by LoadParams
    pose, tip, joints, wind = (_at(s[k], times) for k in _NEEDED)
    zero = (0.0, 0.0, 0.0)
    out = []
    for k, t in enumerate(times):
        p, q = tuple(pose[k, :3]), tuple(pose[k, 3:7])
        r = quat_to_matrix(q)
        hook = tuple(p[i] + sum(r[i][j] * hook_b[j] for j in range(3)) for i in range(3))
        tension = float(joints[k, 4])
        out.append(Snapshot(
            time_ns=int(t), position=p, orientation=q, velocity=zero, angular_velocity=zero,
            bryant_angles=zero, tension=tension, rope_force=zero, hook=hook, boom_tip=tuple(tip[k]),
            wind=tuple(wind[k]), wind_force=zero, effective_area=0.0,
            joint_positions=tuple(joints[k, :4]), joint_velocities=(0.0,) * 4, constraint_error=0.0,
            slack=tension <= 0.0,
        ))
    return out


# Drawing ------------------------------------------------------------------------------------

_BACKGROUND = (0.12, 0.12, 0.14)
_PANE = (0.17, 0.17, 0.2, 1.0)
_GRID = (0.32, 0.32, 0.36, 1.0)
_FOREGROUND = (0.8, 0.8, 0.8)
_SHADES = (1.0, 0.75, 0.5, 0.25)
"""Blends of each marker colour into the background kept in a GIF's palette."""
_CUBE_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def box_faces(marker: Any) -> list[list[tuple[float, float, float]]]:
    """Return the six faces (four corners each, m) of a CUBE marker: its scale, at its pose."""
    o = marker.pose.orientation
    r = np.array(quat_to_matrix((o.w, o.x, o.y, o.z)))
    c = np.array([marker.pose.position.x, marker.pose.position.y, marker.pose.position.z])
    half = 0.5 * np.array([marker.scale.x, marker.scale.y, marker.scale.z])
    corners = [c + r @ (half * np.array([sx, sy, sz])) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    return [[tuple(corners[i]) for i in face] for face in _CUBE_FACES]


def _points(marker: Any) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in marker.points], dtype=np.float64).reshape(-1, 3)


def _cylinder_axis(marker: Any) -> np.ndarray:
    c, h = marker.pose.position, 0.5 * marker.scale.z
    return np.array([[c.x, c.y, c.z - h], [c.x, c.y, c.z + h]])


def _arrow_head(start: np.ndarray, end: np.ndarray, head: float) -> list[np.ndarray]:
    """Return four barbs (two points each) of an arrow's head, in two planes through its axis."""
    axis = end - start
    u = axis / np.linalg.norm(axis)
    a = np.cross(u, (0.0, 0.0, 1.0))
    if np.linalg.norm(a) < 1e-6:
        a = np.cross(u, (1.0, 0.0, 0.0))
    a /= np.linalg.norm(a)
    b = np.cross(u, a)
    base = end - head * u
    return [np.array([end, base + 0.5 * head * side]) for side in (a, -a, b, -b)]


def _rgb(colour: Any) -> tuple[float, float, float]:
    return (colour.r, colour.g, colour.b)


class _Scene:
    """The figure and its artists, updated frame by frame from marker arrays."""

    def __init__(self, arrays: Sequence[Any], title: str) -> None:
        from matplotlib.figure import Figure
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        self.fig = Figure(figsize=(SIZE_PX[0] / 100.0, SIZE_PX[1] / 100.0), dpi=100)
        ax: Any = self.fig.add_axes((0.0, 0.0, 1.0, 0.9), projection='3d')  # mplot3d's Axes3D, untyped
        self.ax = ax
        self._limits(arrays)
        ax.view_init(elev=20.0, azim=-35.0)
        # Dark, as RViz and Foxglove are: the markers' light rope and white labels are made for it.
        self.fig.set_facecolor(_BACKGROUND)
        ax.set_facecolor(_BACKGROUND)
        for axis, name in ((ax.xaxis, 'X'), (ax.yaxis, 'Y'), (ax.zaxis, 'Z')):
            axis.set_pane_color(_PANE)
            axis._axinfo['grid']['color'] = _GRID  # noqa: SLF001 - mplot3d has no public setter
            axis.label.set_color(_FOREGROUND)
            axis.set_label_text(f'{name} [m]')
        ax.tick_params(labelsize=7, colors=_FOREGROUND)
        self.fig.suptitle(title, fontsize=9, y=0.99, color=_FOREGROUND)
        crane = markers.CRANE_COLOUR[:3]
        self.base, = ax.plot([], [], [], color=crane, lw=7.0, solid_capstyle='butt')
        self.turret, = ax.plot([], [], [], color=crane, lw=4.0)
        self.jib, = ax.plot([], [], [], color=crane, lw=4.0)
        self.rope, = ax.plot([], [], [], lw=1.2)
        self.box = Poly3DCollection([], facecolor=markers.LOAD_COLOUR[:3], edgecolor=(0.1, 0.2, 0.4),
                                    linewidths=0.6, shade=False)
        ax.add_collection3d(self.box)
        self.shaft, = ax.plot([], [], [], lw=2.5)
        self.barbs = [ax.plot([], [], [], lw=2.5)[0] for _ in range(4)]
        text = markers.TEXT_COLOUR[:3]
        self.time_text = self.fig.text(0.02, 0.93, '', fontsize=10, family='monospace', color=text)
        self.tension_text = self.fig.text(0.02, 0.02, '', fontsize=10, family='monospace', color=text)
        self.wind_text = self.fig.text(0.98, 0.02, '', fontsize=10, family='monospace', ha='right')
        self.lines = [self.base, self.turret, self.jib, self.rope, self.shaft, *self.barbs]
        self.texts = [self.time_text, self.tension_text, self.wind_text]

    def blit(self, canvas: Any) -> None:
        """Draw the frame onto canvas: the still part once, then only what moves.

        The view and the limits never change, so the axes, panes, ticks and title are drawn once
        and kept (a full draw of the 3-D axes costs ten times the moving artists). The moving ones
        are drawn as a full draw orders them: mplot3d puts collections above the lines.
        """
        if getattr(self, '_still', None) is None:
            for artist in (*self.lines, self.box, *self.texts):
                artist.set_animated(True)
            canvas.draw()  # the still part; it sets the axes' projection the moving artists use
            self._still = canvas.copy_from_bbox(self.fig.bbox)
        canvas.restore_region(self._still)
        for line in self.lines:
            self.ax.draw_artist(line)
        self.box.do_3d_projection()
        self.ax.draw_artist(self.box)
        for text in self.texts:
            self.fig.draw_artist(text)

    def _limits(self, arrays: Sequence[Any]) -> None:
        pts = [np.zeros((1, 3))]
        for array in arrays:
            for m in array.markers:
                if m.action != _M.ADD:
                    continue
                if m.type in (_M.LINE_STRIP, _M.ARROW):
                    pts.append(_points(m))
                elif m.type == _M.CUBE:
                    pts.append(np.array(box_faces(m)).reshape(-1, 3))
                elif m.type == _M.CYLINDER:
                    pts.append(_cylinder_axis(m))
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        span = hi - lo
        pad = 0.05 * max(float(span.max()), 1e-3)
        lo, hi = lo - pad, hi + pad
        self.ax.set_xlim(lo[0], hi[0])
        self.ax.set_ylim(lo[1], hi[1])
        self.ax.set_zlim(lo[2], hi[2])
        self.ax.set_box_aspect(tuple(float(x) for x in hi - lo))

    @staticmethod
    def _line(artist: Any, m: Any, points: np.ndarray | None = None) -> None:
        if m.action != _M.ADD:
            artist.set_visible(False)
            return
        p = _points(m) if points is None else points
        artist.set_data_3d(p[:, 0], p[:, 1], p[:, 2])
        artist.set_color(_rgb(m.color))
        artist.set_visible(True)

    def show(self, array: Any, time_s: float) -> None:
        """Set the artists to a marker array (markers.marker_array) at a sim time, s."""
        parts = {(m.ns, m.id): m for m in array.markers}
        base = parts['crane', 0]
        self._line(self.base, base, _cylinder_axis(base) if base.action == _M.ADD else None)
        self._line(self.turret, parts['crane', 1])
        self._line(self.jib, parts['crane', 2])
        self._line(self.rope, parts['rope', 0])
        self.box.set_verts(box_faces(parts['load', 0]))
        arrow = parts['wind', 0]
        self._line(self.shaft, arrow)
        if arrow.action == _M.ADD:
            start, end = _points(arrow)
            for barb, seg in zip(self.barbs, _arrow_head(start, end, arrow.scale.z)):
                barb.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])
                barb.set_color(_rgb(arrow.color))
                barb.set_visible(True)
        else:
            for barb in self.barbs:
                barb.set_visible(False)
        label = parts['wind', 1]
        self.wind_text.set_text(f'wind {label.text}')
        self.wind_text.set_color(_rgb(label.color))
        self.tension_text.set_text(parts['tension', 0].text)
        self.time_text.set_text(f't = {time_s:7.2f} s')


class _GifFrames:
    """Frames written to a GIF as they are drawn, each the part that changed (Pillow), in one palette.

    The palette is made once: the first frame's colours, and every marker colour exactly with
    three blends of it into the background (anti-aliased edges), so that a colour that appears
    later (a wind band, the slack rope) is drawn as it is. Memory stays that of one frame whatever the length.
    """

    def __init__(self, scene: _Scene, path: Path, fps: float) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        self.scene = scene
        self.canvas = FigureCanvasAgg(scene.fig)
        self.path = path
        self.duration_ms = round(1000.0 / fps)
        self.file: Any = None
        self.palette: Any = None
        self.previous: np.ndarray | None = None

    def _rgb(self) -> Any:
        from PIL import Image

        self.scene.blit(self.canvas)
        return Image.fromarray(np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy(), 'RGB')

    def _make_palette(self, first: Any) -> Any:
        from PIL import Image

        colours = [*markers.LEVEL_COLOURS.values(), markers.CRANE_COLOUR, markers.ROPE_COLOUR,
                   markers.SLACK_ROPE_COLOUR, markers.LOAD_COLOUR, markers.TEXT_COLOUR]
        back = np.array(_BACKGROUND)
        exact = [np.round(255.0 * (f * np.array(c[:3]) + (1.0 - f) * back)).astype(int)
                 for c in colours for f in _SHADES]
        adaptive = first.quantize(colors=GIF_COLOURS - len(exact), method=Image.Quantize.MEDIANCUT,
                                  dither=Image.Dither.NONE)
        rgb = adaptive.getpalette()[: 3 * (GIF_COLOURS - len(exact))]
        for c in exact:
            rgb += [int(x) for x in c]
        palette = Image.new('P', (1, 1))
        palette.putpalette(rgb)
        return palette

    def grab(self) -> None:
        from PIL import GifImagePlugin, Image

        rgb = self._rgb()
        if self.palette is None:
            self.palette = self._make_palette(rgb)
        frame = rgb.quantize(palette=self.palette, dither=Image.Dither.NONE)
        index = np.asarray(frame)
        if self.file is None:
            self.file = self.path.open('wb')
            header, _ = GifImagePlugin.getheader(frame, info={'loop': 0, 'duration': self.duration_ms})
            self.file.write(b''.join(header))
            part, offset = frame, (0, 0)
        else:
            rows, cols = np.nonzero(index != self.previous)
            if rows.size == 0:  # the same picture: one pixel, so the frame (and its time) stays
                rows, cols = np.zeros(1, dtype=np.intp), np.zeros(1, dtype=np.intp)
            box = (int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1)
            part, offset = frame.crop(box), box[:2]
        self.file.write(b''.join(GifImagePlugin.getdata(part, offset, duration=self.duration_ms)))
        self.previous = index

    def finish(self) -> None:
        if self.file is None:
            return
        self.file.write(b';')  # the trailer
        self.file.close()
        self.file = None


class _Mp4Frames:
    """Frames piped to ffmpeg as they are drawn (matplotlib's FFMpegWriter)."""

    def __init__(self, fig: Any, path: Path, fps: float) -> None:
        from matplotlib.animation import FFMpegWriter

        self.writer = FFMpegWriter(fps=fps,  # type: ignore[arg-type]  # any positive frame rate is taken
                                    codec='h264', extra_args=['-pix_fmt', 'yuv420p'])
        self.context = self.writer.saving(fig, str(path), dpi=100)
        self.context.__enter__()

    def grab(self) -> None:
        self.writer.grab_frame()

    def finish(self) -> None:
        self.context.__exit__(None, None, None)


def animate_bag(
    bag: str | Path,
    out: str | Path,
    *,
    speed: float = 1.0,
    fps: float = DEFAULT_FPS,
    on_note: Callable[[str], None] | None = None,
) -> Animation:
    """Write an animation (GIF or MP4, by the suffix of out) of a bag's run; return what was written.

    Args:
        bag: A bag written by simulate or recorded from the node.
        out: The file, .gif or .mp4 (its directory is made).
        speed: Sim seconds shown per second of animation.
        fps: Frames per second of animation.
        on_note: Called with a line to tell the user (the bag recorded no parameters).

    Raises:
        AnimationError: The format cannot be written here (check_output).
        ParameterError: Bad speed or fps, or bad recorded parameters.
        BagError: The bag cannot be read or lacks the outputs.
    """
    bag, out = Path(bag), Path(out)
    kind = check_output(out, speed=speed, fps=fps)
    values, recorded = bag_values(bag)
    if not recorded and on_note is not None:
        on_note(f'{bag}: no parameters recorded in the bag; drawing with the defaults (the paper crane)')
    shown = states(bag, values, speed=speed, fps=fps)
    params = markers.MarkerParams.from_values(values)
    arrays = [markers.marker_array(snap, params) for snap in shown]
    scene = _Scene(arrays, f'{bag.name}   (x{speed:g})')
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f'.{out.stem}.partial{out.suffix}')
    sink = _GifFrames(scene, tmp, fps) if kind == 'gif' else _Mp4Frames(scene.fig, tmp, fps)
    try:
        for snap, array in zip(shown, arrays):
            scene.show(array, snap.time_ns * 1e-9)
            sink.grab()
    finally:
        sink.finish()
    try:
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return Animation(out, len(shown), speed / fps, fps)
