"""Tests of the animations: frames and timing of a GIF read back with Pillow, what they show, the formats."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import read_messages
from crane_wind_sim.messages import markers
from crane_wind_sim.messages.markers import LEVEL_COLOURS, WindLevel
from crane_wind_sim.visualisation.animate import check_output, frame_times

POSE = '/load/pose'


def simulate(out: Path, seconds: float, *extra: str) -> Path:
    """Simulate the paper's crane cycle (slewing from t = 0) for seconds into the bag out."""
    args = ['simulate', '--scenario', 'paper-crane-cycle', '--duration', str(seconds), '--out', str(out), '--quiet']
    assert main([*args, *extra]) == 0
    return out


@pytest.fixture(scope='module')
def short_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Return a 3-s bag of the crane slewing under the recorded gusts (calm: under 10 m/s)."""
    return simulate(tmp_path_factory.mktemp('bag') / 'short', 3.0)


def frames(gif: Path) -> tuple[list[np.ndarray], list[int]]:
    """Return every frame of a GIF as RGB arrays, and their durations, ms."""
    out, durations = [], []
    with Image.open(gif) as im:
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info['duration'])
            out.append(np.asarray(im.convert('RGB'), dtype=np.int16))
    return out, durations


def near(frame: np.ndarray, rgba: tuple[float, ...], tolerance: int = 12) -> np.ndarray:
    """Return the mask of the pixels within tolerance (per channel, of 255) of a colour."""
    target = np.round(255.0 * np.array(rgba[:3])).astype(np.int16)
    return np.all(np.abs(frame - target) <= tolerance, axis=-1)


def test_frame_times_every_speed_over_fps() -> None:
    """From the first pose every speed / fps s, the last not after the last pose."""
    assert frame_times(10, 2_000_000_010, speed=1.0, fps=10.0).tolist() == [10 + k * 100_000_000 for k in range(21)]
    assert frame_times(0, 1_999_999_999, speed=1.0, fps=10.0).size == 20
    assert frame_times(0, 3_000_000_000, speed=2.0, fps=5.0).tolist() == [0, 400_000_000 * 1, 800_000_000,
                                                                         1_200_000_000, 1_600_000_000,
                                                                         2_000_000_000, 2_400_000_000,
                                                                         2_800_000_000]
    assert frame_times(5, 5, speed=1.0, fps=10.0).tolist() == [5]


@pytest.mark.parametrize(('speed', 'fps'), [(1.0, 10.0), (2.0, 5.0)])
def test_gif_has_a_frame_every_speed_over_fps_of_sim_time(short_bag: Path, tmp_path: Path, speed: float,
                                                          fps: float) -> None:
    """plot --animate FILE.gif: the PNGs, and a GIF of one frame per speed / fps s of the run at 1 / fps s each."""
    gif = tmp_path / 'run.gif'
    code = main(['plot', str(short_bag), '--out', str(tmp_path / 'plots'), '--animate', str(gif),
                 '--speed', str(speed), '--fps', str(fps)])
    assert code == 0
    assert len(list((tmp_path / 'plots').glob('*.png'))) == 4
    stamps = [m.time_ns for m in read_messages(short_bag, topics={POSE: 'geometry_msgs/msg/PoseStamped'})]
    expected = math.floor((stamps[-1] - stamps[0]) * 1e-9 * fps / speed + 1e-9) + 1
    images, durations = frames(gif)
    assert len(images) == expected
    assert durations == [round(1000.0 / fps)] * expected
    with Image.open(gif) as im:
        assert im.info['loop'] == 0 and im.size == (640, 480)


def test_gif_frames_show_the_load_moving_with_the_slew(short_bag: Path, tmp_path: Path) -> None:
    """The box (its face colour) moves across the picture as the crane slews; every frame differs (the clock)."""
    gif = tmp_path / 'run.gif'
    assert main(['plot', str(short_bag), '--out', str(tmp_path / 'plots'), '--animate', str(gif)]) == 0
    images, _ = frames(gif)
    centres = []
    for frame in images:
        ys, xs = np.nonzero(near(frame, markers.LOAD_COLOUR))
        assert xs.size > 200  # the box is in every frame
        centres.append((xs.mean(), ys.mean()))
    centres = np.array(centres)
    moved = np.hypot(*(centres[1:] - centres[:-1]).T)
    assert np.hypot(*(centres[-1] - centres[0])) > 20.0  # pixels: 0.2 rad of slew at 8.8 m
    assert moved[:3].sum() < moved[-3:].sum()  # the slew starts from rest with its 0.5 s ramp
    assert all(not np.array_equal(a, b) for a, b in zip(images, images[1:]))


@pytest.mark.parametrize(('wind', 'level'), [(18.0, WindLevel.ANCHOR), (12.0, WindLevel.RESTRICTED)])
def test_wind_arrow_in_its_band_colour(tmp_path: Path, wind: float, level: WindLevel) -> None:
    """A steady 18 m/s draws the arrow orange (anchor, halve the load), 12 m/s yellow (restricted); no other band."""
    bag = simulate(tmp_path / 'windy', 1.0, '--wind', f'constant:speed={wind}')
    gif = tmp_path / 'windy.gif'
    assert main(['plot', str(bag), '--out', str(tmp_path / 'plots'), '--animate', str(gif)]) == 0
    images, _ = frames(gif)
    last = images[-1]
    assert near(last, LEVEL_COLOURS[level]).sum() > 100
    for other in (WindLevel.NORMAL, WindLevel.ANCHOR, WindLevel.STOP):
        if other != level:
            assert near(last, LEVEL_COLOURS[other]).sum() == 0, other.name


def test_calm_wind_arrow_is_green(short_bag: Path, tmp_path: Path) -> None:
    """Under 10 m/s (the recorded gusts' first seconds) the arrow and label are green."""
    gif = tmp_path / 'calm.gif'
    assert main(['plot', str(short_bag), '--out', str(tmp_path / 'plots'), '--animate', str(gif)]) == 0
    images, _ = frames(gif)
    assert near(images[-1], LEVEL_COLOURS[WindLevel.NORMAL]).sum() > 50
    assert near(images[-1], LEVEL_COLOURS[WindLevel.ANCHOR]).sum() == 0


def test_mp4_without_ffmpeg_is_one_line_and_exit_2(short_bag: Path, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """No ffmpeg: exit 2 with one line that says so, before any plot is drawn."""
    from matplotlib import rcParams

    monkeypatch.setitem(rcParams, 'animation.ffmpeg_path', 'no-such-ffmpeg')
    plots = tmp_path / 'plots'
    assert main(['plot', str(short_bag), '--out', str(plots), '--animate', str(tmp_path / 'run.mp4')]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "an MP4 needs ffmpeg, and 'no-such-ffmpeg' is not on the PATH" in err
    assert not plots.exists() and not (tmp_path / 'run.mp4').exists()


def test_mp4_where_ffmpeg_is(short_bag: Path, tmp_path: Path) -> None:
    """With ffmpeg: an MP4 file (an ISO media file: 'ftyp' at byte 4)."""
    from matplotlib import animation

    if not animation.writers.is_available('ffmpeg'):
        pytest.skip('no ffmpeg on this machine')
    mp4 = tmp_path / 'run.mp4'
    assert main(['plot', str(short_bag), '--out', str(tmp_path / 'plots'), '--animate', str(mp4)]) == 0
    assert mp4.read_bytes()[4:8] == b'ftyp'


@pytest.mark.parametrize(('args', 'text'), [
    (['--animate', 'run.avi'], "an animation must end in .gif or .mp4, got '.avi'"),
    (['--animate', 'run'], "an animation must end in .gif or .mp4, got 'no suffix'"),
    (['--animate', 'run.gif', '--speed', '0'], '--speed must be in (0, 1e4], got 0.0'),
    (['--animate', 'run.gif', '--fps', '100'], '--fps must be in (0, 50]'),
])
def test_bad_animation_options_exit_2(short_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                      args: list[str], text: str) -> None:
    """A bad file suffix, speed or frame rate: one line naming it, exit 2."""
    args = [a if not a.startswith('run') else str(tmp_path / a) for a in args]
    try:
        code = main(['plot', str(short_bag), '--out', str(tmp_path / 'plots'), *args])
    except SystemExit as exc:  # an option refused by its check while the arguments are parsed
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert text in err and len(err.strip().splitlines()) == 1


def test_check_output_names_the_format() -> None:
    """check_output gives the format by the suffix, in any case."""
    assert check_output('a/b.GIF') == 'gif'


def test_a_bag_without_the_outputs_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An input-only bag (the shipped wind record) has nothing to animate: exit 2 naming what is missing."""
    from crane_wind_sim.resources import share_path

    bag = share_path('bags', 'paper_wind_tunnel_inputs')
    assert main(['plot', str(bag), '--out', str(tmp_path / 'p'), '--animate', str(tmp_path / 'a.gif')]) == 2
    assert 'no messages on /load/pose' in capsys.readouterr().err


def test_drawing_only_what_moves_gives_the_full_draw_pixel_for_pixel(short_bag: Path) -> None:
    """Every GIF frame keeps the still part of one full draw and draws the moving artists on it:
    each frame equals a full draw of the same scene, pixel for pixel, across the slew."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from crane_wind_sim.visualisation.animate import _Scene, bag_values, states

    values, _ = bag_values(short_bag)
    shown = states(short_bag, values, speed=1.0, fps=10.0)
    params = markers.MarkerParams.from_values(values)
    arrays = [markers.marker_array(snap, params) for snap in shown]
    blitted, full = _Scene(arrays, 'x'), _Scene(arrays, 'x')
    blit_canvas, full_canvas = FigureCanvasAgg(blitted.fig), FigureCanvasAgg(full.fig)
    first = None
    for k in (0, len(arrays) // 2, len(arrays) - 1):
        t = shown[k].time_ns * 1e-9
        blitted.show(arrays[k], t)
        blitted.blit(blit_canvas)
        full.show(arrays[k], t)
        full_canvas.draw()
        got = np.asarray(blit_canvas.buffer_rgba())
        assert np.array_equal(got, np.asarray(full_canvas.buffer_rgba())), f'frame {k}'
        first = got.copy() if first is None else first
    assert not np.array_equal(first, got)  # the frames compared differ: the load moved
