"""Parser for the original UCY ``.vsp`` spline annotations (docs/data.md §2a).

Format (plain text, CRLF; a comment starts at ``" - "`` and runs to the end of the line;
numbers may start with ``-``)::

    N - the number of splines
    K - Num of control points          (then K lines:)
    x y frame gaze - (2D point, m_id)  pixels, origin at the image centre, y up; 25 fps frame

repeated N times. ``students003.vsp`` has obstacle blocks after the N splines; reading
stops after spline N. One spline is one pedestrian; its id is its 1-based position in the
file, so dropped splines leave gaps (the Social-GAN ``.txt`` files use the same ids).

Every problem raises :class:`socialnav.errors.InputError` naming the file, the line number
(1-based) and what was expected; that includes numbers outside the range checks
(:data:`MAX_ABS_PIXEL`, :data:`MAX_VSP_FRAME`). A UTF-8 byte-order mark at the start is accepted.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from socialnav.config import DataConfig, PixelToMetre
from socialnav.data.interpolate import Track, fast_motion, fastest, resample_tracks, split_at_gaps
from socialnav.data.scene import Scene
from socialnav.errors import InputError

# The .vsp frame indices are video frames of the 25 fps UCY videos (docs/method.md §1).
VSP_VIDEO_FPS = 25.0
_COMMENT = " - "
# Range checks of a control point (generous: the images are 720 x 576 px around their centre and the
# longest UCY video has ~10^4 frames). Beyond them a number is damage, and would make inf positions
# (|x| = 1e300) or ask for a dense scene of any size (a last frame of 7e9: 53 GiB).
MAX_ABS_PIXEL = 1e5            # |x|, |y| in pixels
MAX_VSP_FRAME = 10_000_000     # frames lie in [0, MAX_VSP_FRAME] (111 hours at 25 fps)
_MAX_COUNT_DIGITS = 9          # a spline or control-point count has at most this many digits


@dataclass(frozen=True)
class Spline:
    """One pedestrian's control points as written in the file.

    Attributes:
        ped_id: 1-based position of the spline in the file.
        line: 1-based line number of its ``K - Num of control points`` header.
        x_px, y_px: ``[K]`` float64 pixels, origin at the image centre, y up.
        frames: ``[K]`` int64 video frames (25 fps), strictly increasing.
        gaze: ``[K]`` float64 viewing direction, degrees (0 = up in the image).
        lines: ``[K]`` int64 line of each control point (None: unknown).
    """

    ped_id: int
    line: int
    x_px: np.ndarray
    y_px: np.ndarray
    frames: np.ndarray
    gaze: np.ndarray
    lines: np.ndarray | None = None

    @property
    def n_points(self) -> int:
        return int(self.frames.size)

    def metres(self, p2m: PixelToMetre) -> np.ndarray:
        """``[K, 2]`` positions in metres: ``x = sx (x_px + ox)``, ``y = sy (y_px + oy)``."""
        return np.stack([p2m.x_scale * (self.x_px + p2m.x_offset),
                         p2m.y_scale * (self.y_px + p2m.y_offset)], axis=1)


@dataclass(frozen=True)
class VspScene:
    """A parsed and resampled .vsp file with its provenance.

    Attributes:
        scene: the Scene at ``DataConfig.fps`` (metres, m/s).
        n_splines: splines announced (and read) in the file.
        dropped: splines left out, ``{"ped_id", "line", "control_points", "reason"}``.
        sha256: hex digest of the file's bytes.
        source: the file read.
        splits: splines cut at a gap, ``{"ped_id", "new_ped_id", "line", "gap_frames"}``.
        fast: pedestrians with a step faster than data.max_speed, ``{"ped_id", "speed_mps", "line"}``.
        fastest_mps: the fastest step between consecutive control points of a kept spline, m/s.
    """

    scene: Scene
    n_splines: int
    dropped: list[dict]
    sha256: str
    source: Path
    splits: list[dict] = field(default_factory=list)
    fast: list[dict] = field(default_factory=list)
    fastest_mps: float = 0.0


def _fields(text: str) -> list[str]:
    """Whitespace-separated fields before the comment (``" - "``)."""
    cut = text.find(_COMMENT)
    return (text if cut < 0 else text[:cut]).split()


def _count(path: Path, lineno: int, text: str, what: str) -> int:
    fields = _fields(text)
    # isdigit() alone admits '²' and other Unicode digits that int() refuses.
    if (len(fields) != 1 or not (fields[0].isascii() and fields[0].isdigit())
            or len(fields[0].lstrip("0")) > _MAX_COUNT_DIGITS or int(fields[0]) < 1):
        raise InputError(f"{path}:{lineno}: expected '<count> - {what}' with a positive integer count, "
                         f"got {text.strip()!r}")
    return int(fields[0])


def _point(path: Path, lineno: int, text: str) -> tuple[float, float, int, float]:
    fields = _fields(text)
    if len(fields) != 4:
        raise InputError(f"{path}:{lineno}: expected a control point 'x y frame gaze - ...' (4 numbers), "
                         f"got {len(fields)} field(s): {text.strip()!r}")
    try:
        x, y, frame, gaze = (float(f) for f in fields)
    except ValueError:
        raise InputError(f"{path}:{lineno}: expected 4 numbers 'x y frame gaze', got {text.strip()!r}") from None
    if not np.isfinite([x, y, frame, gaze]).all():
        raise InputError(f"{path}:{lineno}: expected finite numbers, got {text.strip()!r}")
    if abs(x) > MAX_ABS_PIXEL or abs(y) > MAX_ABS_PIXEL:
        raise InputError(f"{path}:{lineno}: pixel coordinate out of range: expected |x|, |y| <= {MAX_ABS_PIXEL:g} "
                         f"(the image is 720 x 576 px), got {text.strip()!r}")
    if frame != round(frame) or not 0 <= frame <= MAX_VSP_FRAME:
        raise InputError(f"{path}:{lineno}: expected an integer frame in [0, {MAX_VSP_FRAME}], got {fields[2]!r}")
    return x, y, int(frame), gaze


def _decode(path: Path, data: bytes) -> list[str]:
    try:
        text = data.decode("utf-8-sig")   # a byte-order mark at the start (some editors write one) is dropped
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise InputError(f"{path}:{line}: expected a text file, found a byte that is not UTF-8") from None
    return text.splitlines()


def parse_vsp_text(path: Path, data: bytes) -> list[Spline]:
    """Parse the bytes of a .vsp file into its N splines (no conversion, nothing dropped)."""
    lines = _decode(path, data)
    # (line number, text) of the non-blank lines, in order.
    numbered = [(i + 1, t) for i, t in enumerate(lines) if t.strip()]
    if not numbered:
        raise InputError(f"{path}: empty file; expected line 1 'N - the number of splines'")
    it = iter(numbered)
    lineno, text = next(it)
    n_splines = _count(path, lineno, text, "the number of splines")
    splines: list[Spline] = []
    for s in range(1, n_splines + 1):
        nxt = next(it, None)
        if nxt is None:
            raise InputError(f"{path}:{lineno}: file ends after {s - 1} of the {n_splines} announced splines; "
                             f"expected spline {s} ('K - Num of control points') after line {lineno}")
        lineno, text = nxt
        header = lineno
        k = _count(path, lineno, text, "Num of control points")
        pts: list[tuple[float, float, int, float]] = []
        point_lines: list[int] = []
        for j in range(k):
            nxt = next(it, None)
            if nxt is None:
                raise InputError(f"{path}:{lineno}: file ends inside spline {s} (header line {header}) after "
                                 f"{j} of its {k} announced control points; expected 'x y frame gaze'")
            lineno, text = nxt
            pt = _point(path, lineno, text)
            if pts and pt[2] <= pts[-1][2]:
                raise InputError(f"{path}:{lineno}: spline {s} (header line {header}): frame {pt[2]} does not "
                                 f"increase on the previous control point's frame {pts[-1][2]}; expected "
                                 f"strictly increasing frames")
            pts.append(pt)
            point_lines.append(lineno)
        arr = np.array(pts, np.float64)
        splines.append(Spline(ped_id=s, line=header, x_px=arr[:, 0], y_px=arr[:, 1],
                              frames=arr[:, 2].astype(np.int64), gaze=arr[:, 3],
                              lines=np.array(point_lines, np.int64)))
    # Anything after spline N (students003: line and cylinder obstacles) is not pedestrian data.
    return splines


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: file not found; expected a UCY .vsp annotation (run `socialnav fetch`)") from None
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None


def read_vsp(path: str | Path) -> tuple[list[Spline], str]:
    """Read a .vsp file; return its splines and the sha256 of its bytes."""
    path = Path(path)
    data = _read_bytes(path)
    return parse_vsp_text(path, data), hashlib.sha256(data).hexdigest()


def _splines_to_scene(name: str, splines: list[Spline], config: DataConfig, pixel_to_metre: PixelToMetre | None,
                      source: Path | None) -> tuple[Scene, list[dict], list[dict], list[dict], float]:
    """The scene, dropped splines, splits at gaps (``data.max_gap_s``), fast motion (``data.max_speed``) and the
    fastest step between control points (m/s)."""
    p2m = pixel_to_metre or PixelToMetre()
    headers = {sp.ped_id: sp.line for sp in splines}
    tracks = [Track(ped_id=sp.ped_id, frames=sp.frames.astype(np.float64), xy=sp.metres(p2m), lines=sp.lines)
              for sp in splines]
    next_id = max((sp.ped_id for sp in splines), default=0) + 1
    tracks, splits = split_at_gaps(tracks, config.max_gap_s * VSP_VIDEO_FPS, next_id)
    new = {d["new_ped_id"] for d in splits}
    dropped: list[dict] = []
    kept: list[Track] = []
    for tr in tracks:
        if tr.n_samples < config.min_control_points:
            dropped.append({"ped_id": tr.ped_id, "line": tr.line() if tr.ped_id in new else headers[tr.ped_id],
                            "control_points": tr.n_samples,
                            "reason": f"{tr.n_samples} control points < min_control_points "
                                      f"{config.min_control_points}"})
        else:
            kept.append(tr)
    if not kept:
        where = f"{source}: scene {name}" if source is not None else f"scene {name}"
        raise InputError(f"{where}: every one of the {len(splines)} splines has fewer than "
                         f"min_control_points={config.min_control_points} control points")
    fast = fast_motion(kept, VSP_VIDEO_FPS, config.max_speed)
    scene, unsampled = resample_tracks(name, kept, video_fps=VSP_VIDEO_FPS, fps=config.fps,
                                       method=config.interpolation, source=source)
    by_id = {tr.ped_id: tr for tr in kept}
    for d in unsampled:
        tr = by_id[d["ped_id"]]
        dropped.append({"ped_id": tr.ped_id, "line": headers.get(tr.ped_id, tr.line()), "control_points": tr.n_samples,
                        "reason": d["reason"]})
    dropped.sort(key=lambda d: d["ped_id"])
    return scene, dropped, splits, fast, fastest(kept, VSP_VIDEO_FPS)


def load_vsp_scene(path: str | Path, name: str, config: DataConfig, *, sha256: str | None = None,
                   pixel_to_metre: PixelToMetre | None = None) -> VspScene:
    """Read, verify and resample one scene's .vsp file.

    Args:
        path: the .vsp file.
        name: scene name.
        config: the ``data`` params (interpolation, min_control_points, fps).
        pixel_to_metre: the pixel -> metre map (None: UCY's, ``PixelToMetre()``).
        sha256: expected hex digest of the file (None: not checked).
    """
    path = Path(path)
    data = _read_bytes(path)
    digest = hashlib.sha256(data).hexdigest()
    # Checked before parsing: a different file would otherwise fail with a misleading line error.
    if sha256 is not None and digest != sha256:
        raise InputError(f"{path}: sha256 mismatch for scene {name}: expected {sha256}, got {digest} "
                         f"(a different or damaged file; run `socialnav fetch` again)")
    splines = parse_vsp_text(path, data)
    scene, dropped, splits, fast, top = _splines_to_scene(name, splines, config, pixel_to_metre, source=path)
    return VspScene(scene=scene, n_splines=len(splines), dropped=dropped, sha256=digest, source=path, splits=splits,
                    fast=fast, fastest_mps=top)
