"""The raw-file parsers (.vsp, Social-GAN, obsmat) on damaged real files: a valid Scene or an InputError, nothing else.

Property-based (hypothesis): small pieces of the real UCY files (a few splines of students003.vsp,
a few hundred rows of students003.txt and of its OpenTraj obsmat.txt) are mutated - bytes
flipped, inserted or cut, lines inserted, deleted, duplicated or replaced, numbers replaced by
huge, non-finite or malformed ones, a BOM put in front - and each parser must either return a
Scene with finite positions and velocities or raise the project's InputError. Derandomized, so
every run (and CI) tries the same examples; sized to run in a few seconds. The known-answer cases
of the range checks (issue 13) come first.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from socialnav.config import DataConfig
from socialnav.data.scene import MAX_DENSE_CELLS, Scene
from socialnav.data.text_formats import (
    MAX_ABS_METRES,
    MAX_FRAME,
    OBSMAT,
    SOCIAL_GAN,
    load_text_scene,
    read_rows,
)
from socialnav.data.vsp import MAX_ABS_PIXEL, MAX_VSP_FRAME, load_vsp_scene
from socialnav.errors import InputError

CONFIG = DataConfig()
VIDEO_FPS = 25.0
FUZZ = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


# ----------------------------------------------------------------------------- small real inputs
def _vsp_head(mirror: Path, n_splines: int = 6) -> bytes:
    """The first ``n_splines`` splines of students003.vsp as a file of their own (CRLF, original comments)."""
    lines = (mirror / "students003.vsp").read_bytes().split(b"\r\n")
    out, i = [f"{n_splines} - the number of splines".encode()], 1
    for _ in range(n_splines):
        k = int(lines[i].split()[0])
        out += lines[i: i + 1 + k]
        i += 1 + k
    return b"\r\n".join(out) + b"\r\n"


def _rows_head(path: Path, n_rows: int, n_columns: int, ped_column: int = 1) -> bytes:
    """The first ``n_rows`` rows of a frame-indexed file, without the pedestrians that have a single row there."""
    rows = [ln for ln in path.read_bytes().splitlines() if ln.strip()][:n_rows]
    peds = [ln.split()[ped_column] for ln in rows]
    keep = [ln for ln, p in zip(rows, peds) if peds.count(p) >= 2 and len(ln.split()) == n_columns]
    return b"\n".join(keep) + b"\n"


class _Inputs(dict):
    """The unmutated inputs by format; a short repr, so a falsifying example prints only its mutations."""

    def __repr__(self) -> str:
        return f"<real inputs: {', '.join(f'{k} {len(v)} bytes' for k, v in self.items())}>"


@pytest.fixture(scope="module")
def inputs(mirror) -> dict[str, bytes]:
    return _Inputs(vsp=_vsp_head(mirror), social_gan=_rows_head(mirror / "students003.txt", 300, 4),
                   obsmat=_rows_head(mirror / "opentraj_obsmat" / "students03" / "obsmat.txt", 300, 8))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def _load(kind: str, path: Path) -> Scene:
    if kind == "vsp":
        return load_vsp_scene(path, "students003", CONFIG).scene
    fmt = SOCIAL_GAN if kind == "social_gan" else OBSMAT
    return load_text_scene(path, "students003", fmt=fmt, video_fps=VIDEO_FPS, fps=CONFIG.fps,
                           method=CONFIG.interpolation).scene


def _write(folder: Path, kind: str, data: bytes) -> Path:
    path = folder / ("students003.vsp" if kind == "vsp" else f"{kind}.txt")
    path.write_bytes(data)
    return path


def test_the_unmutated_inputs_parse(inputs, scratch):
    for kind, data in inputs.items():
        scene = _load(kind, _write(scratch, kind, data))
        assert scene.n_peds >= 3 and np.isfinite(scene.positions).all(), kind


# ----------------------------------------------------------------------------- range checks, BOM
def _one_spline(x: str = "10.0", y: str = "20.0", frame: str = "40") -> bytes:
    """A .vsp file of one spline whose second control point (line 4) is ``x y frame``."""
    return ("1 - the number of splines\r\n4 - Num of control points\r\n"
            "0.0 0.0 0 0.0 - (2D point, m_id)\r\n"
            f"{x} {y} {frame} 0.0 - (2D point, m_id)\r\n"
            "50.0 50.0 80 0.0 - (2D point, m_id)\r\n"
            "60.0 60.0 120 0.0 - (2D point, m_id)\r\n").encode()


@pytest.mark.parametrize(("x", "y", "frame", "says"), [
    ("1e300", "20.0", "40", "pixel coordinate"),
    ("10.0", "-1e300", "40", "pixel coordinate"),
    (str(MAX_ABS_PIXEL * 1.01), "0", "40", "pixel coordinate"),
    ("10.0", "20.0", "7000000000", "frame"),
    ("10.0", "20.0", str(MAX_VSP_FRAME + 1), "frame"),
    ("10.0", "20.0", "-5", "frame"),
    ("nan", "20.0", "40", "finite"),
    ("10.0", "20.0", "1e999", "finite"),
])
def test_vsp_rejects_out_of_range_control_points_naming_file_and_line(x, y, frame, says, scratch):
    path = _write(scratch, "vsp", _one_spline(x, y, frame))
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}:4: .*{says}"):
        load_vsp_scene(path, "students003", CONFIG)


def test_vsp_accepts_the_bounds_themselves(scratch):
    path = _write(scratch, "vsp", _one_spline(str(MAX_ABS_PIXEL), str(-MAX_ABS_PIXEL), "40"))
    assert np.isfinite(load_vsp_scene(path, "students003", CONFIG).scene.positions).all()


def test_vsp_counts_must_be_plain_decimal_integers(scratch):
    for count in ("²", "1" * 5000, "0x3"):
        path = _write(scratch, "vsp", f"{count} - the number of splines\r\n".encode())
        with pytest.raises(InputError, match=rf"^{re.escape(str(path))}:1: "):
            load_vsp_scene(path, "students003", CONFIG)


def test_splines_far_apart_in_time_fail_instead_of_allocating_without_bound(scratch):
    """Pedestrians ~10^7 frames apart: each frame in range, but a dense [T, P] scene beyond MAX_DENSE_CELLS."""
    n = MAX_DENSE_CELLS // MAX_VSP_FRAME + 1
    early = "4 - Num of control points\r\n" + "".join(f"{f} 0 {f} 0 - x\r\n" for f in range(4))
    late = "4 - Num of control points\r\n" + "".join(f"{f} 0 {MAX_VSP_FRAME - 3 + f} 0 - x\r\n" for f in range(4))
    path = _write(scratch, "vsp", (f"{n + 1} - the number of splines\r\n" + early + late * n).encode())
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}: .*dense"):
        load_vsp_scene(path, "students003", CONFIG)
    path = _write(scratch, "social_gan", f"0 1 0 0\n10 1 1 1\n{MAX_FRAME - 10} 2 0 0\n{MAX_FRAME} 2 1 1\n"
                  f"{MAX_FRAME - 10} 3 0 0\n{MAX_FRAME} 3 1 1\n".encode())
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}: .*dense"):
        _load("social_gan", path)


@pytest.mark.parametrize(("row", "says"), [
    ("0 1 1e300 2.0", "metres"),
    ("0 1 2.0 -20000", "metres"),
    ("70000000000 1 2.0 3.0", "frame"),
    (f"{MAX_FRAME + 10} 1 2.0 3.0", "frame"),
    ("-10 1 2.0 3.0", "frame"),
    ("0 1e300 2.0 3.0", "pedestrian id"),
    ("0 1 nan 3.0", "finite"),
    ("0 1 2.0 inf", "finite"),
])
def test_social_gan_rejects_out_of_range_rows_naming_file_and_line(row, says, scratch):
    path = _write(scratch, "social_gan", f"10 1 1.0 1.0\n{row}\n20 1 1.5 1.0\n".encode())
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}:2: .*{says}"):
        read_rows(path, SOCIAL_GAN)


def test_obsmat_rejects_out_of_range_positions(scratch):
    path = _write(scratch, "obsmat", b"1 1 1.0 0 1.0 0 0 0\n11 1 2.0 0 -1e5 0 0 0\n")
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}:2: .*metres"):
        read_rows(path, OBSMAT)
    assert MAX_ABS_METRES == pytest.approx(1e4)


@pytest.mark.parametrize("kind", ["vsp", "social_gan", "obsmat"])
def test_a_utf8_bom_at_the_start_is_accepted(kind, inputs, scratch):
    plain = _load(kind, _write(scratch, kind, inputs[kind]))
    with_bom = _load(kind, _write(scratch, kind, b"\xef\xbb\xbf" + inputs[kind]))
    np.testing.assert_array_equal(plain.positions, with_bom.positions)


# ----------------------------------------------------------------------------- the fuzzer
_ODD_NUMBERS = ["1e300", "-1e300", "7000000000", "-7e9", "nan", "inf", "-inf", "1e-320", "9" * 400, "-0", "0x10",
                "1_0", "\u0663", "\u00b2", "-", " - ", "100000", "100001", "-100000.5", "10000000", "10000001",
                "1e4", "-10001", "1e999", "4294967296", "9223372036854775808", "0.5", "2.5e1"]
_NUMBER = st.one_of(st.sampled_from(_ODD_NUMBERS), st.integers(-10**12, 10**12).map(str),
                    st.floats(allow_nan=True, allow_infinity=True).map(repr))
_TOKEN = st.one_of(_NUMBER, st.text(max_size=6))
_LINE = st.lists(_TOKEN, max_size=9).map(" ".join)
_POS = st.integers(0, 10**6)
_MUTATION = st.one_of(
    st.tuples(st.just("flip"), _POS, st.integers(1, 255)),
    st.tuples(st.just("truncate"), _POS),
    st.tuples(st.just("insert_bytes"), _POS, st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("insert_line"), _POS, _LINE),
    st.tuples(st.just("replace_line"), _POS, _LINE),
    st.tuples(st.just("delete_line"), _POS),
    st.tuples(st.just("duplicate_line"), _POS),
    st.tuples(st.just("replace_token"), _POS, _TOKEN),
    st.tuples(st.just("replace_number"), _POS, _NUMBER),
    st.tuples(st.just("replace_number"), _POS, _NUMBER),   # twice: numbers are what the parsers check most
    st.tuples(st.just("bom")),
)
_MUTATIONS = st.lists(_MUTATION, min_size=1, max_size=4)


_NUMERIC = rb"(?<!\S)[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?!\S)"   # a whole field that is a number


def _mutate(data: bytes, mutations: list[tuple]) -> bytes:
    for op, *args in mutations:
        if op == "bom":
            data = b"\xef\xbb\xbf" + data
            continue
        if op in ("flip", "truncate", "insert_bytes"):
            i = args[0] % (len(data) + 1)
            if op == "flip" and i < len(data):
                data = data[:i] + bytes([data[i] ^ args[1]]) + data[i + 1:]
            elif op == "truncate":
                data = data[:i]
            elif op == "insert_bytes":
                data = data[:i] + args[1] + data[i:]
            continue
        if op in ("replace_token", "replace_number"):
            tokens = list(re.finditer(_NUMERIC if op == "replace_number" else rb"\S+", data))
            if tokens:
                m = tokens[args[0] % len(tokens)]
                data = data[: m.start()] + args[1].encode() + data[m.end():]
            continue
        lines = data.split(b"\n")
        i = args[0] % (len(lines) + 1)
        if op == "insert_line":
            lines.insert(i, args[1].encode())
        elif i < len(lines):
            if op == "replace_line":
                lines[i] = args[1].encode()
            elif op == "delete_line":
                del lines[i]
            elif op == "duplicate_line":
                lines.insert(i, lines[i])
        data = b"\n".join(lines)
    return data


def _scene_or_input_error(kind: str, path: Path) -> None:
    try:
        scene = _load(kind, path)
    except InputError:
        return
    assert isinstance(scene, Scene) and scene.n_peds >= 1
    assert np.isfinite(scene.positions).all() and np.isfinite(scene.velocities).all()


@FUZZ
@given(mutations=_MUTATIONS)
def test_fuzz_vsp(mutations, inputs, scratch):
    _scene_or_input_error("vsp", _write(scratch, "vsp", _mutate(inputs["vsp"], mutations)))


@FUZZ
@given(mutations=_MUTATIONS)
def test_fuzz_social_gan(mutations, inputs, scratch):
    _scene_or_input_error("social_gan", _write(scratch, "social_gan", _mutate(inputs["social_gan"], mutations)))


@FUZZ
@given(mutations=_MUTATIONS)
def test_fuzz_obsmat(mutations, inputs, scratch):
    _scene_or_input_error("obsmat", _write(scratch, "obsmat", _mutate(inputs["obsmat"], mutations)))
