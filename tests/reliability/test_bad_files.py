"""Bad files and bad output folders (issue 13): one line ``error: <file>: <what>`` on stderr, exit 2, no output.

Every case damages one artifact a stage reads (a parsed scene, an expert ``.npz``, ``selected.json``)
or makes the output impossible to write (read-only, full disk, a file where a folder belongs), then
runs the command in-process (typer's CliRunner) and checks the message, the exit code and that
nothing half-written stays behind. Two cases run the real ``socialnav`` in a subprocess to check
the exact stderr line; a full disk is simulated by making the writer raise ENOSPC (or by writing
to ``/dev/full``).
"""

from __future__ import annotations

import errno
import io
import json
import os
import re
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import typer
import yaml
from typer.testing import CliRunner

from pipeline.cli import _run, app
from socialnav.artifacts import ScenesFolder, Selection
from socialnav.data.synthetic import scene_from_tracks, straight_track
from socialnav.demos.expert import load_expert
from socialnav.errors import InputError
from socialnav.io import ensure_writable_dir, write_npz
from tests.support import error_line

runner = CliRunner()
SCENE = "students003"


# ----------------------------------------------------------------------------- helpers
def _cli(*args) -> object:
    return runner.invoke(app, [str(a) for a in args], env={"NO_COLOR": "1"})


def _only_error_line(result) -> str:
    """Like :func:`_error_line` for failures before any work started: stderr is exactly that one line."""
    line = error_line(result)
    assert result.stderr.strip() == line, result.stderr
    return line


def _no_output(out: Path) -> bool:
    """Nothing was written to ``out``: absent, or (train makes its run folder before reading) an empty folder."""
    return not out.exists() or (out.is_dir() and not any(out.iterdir()))


def _leftovers(folder: Path) -> list[str]:
    """Temporary files or folders of an atomic write left anywhere below ``folder``."""
    return sorted(str(p) for p in Path(folder).rglob("*.tmp")) if Path(folder).exists() else []


def _tiny_scene():
    tracks = [straight_track((0, 0), (1, 0), 30), straight_track((0, 3), (0.5, 0.2), 50),
              straight_track((5, 5), (-1, 0), 20)]
    return scene_from_tracks(tracks, starts=[0, 5, 10], name=SCENE)


@pytest.fixture
def scenes(tmp_path) -> Path:
    """A scenes folder with one tiny valid scene (``students003.parquet`` + ``.json``)."""
    folder = tmp_path / "scenes"
    ScenesFolder(folder).save(_tiny_scene())
    return folder


@pytest.fixture
def params_file(tmp_path) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({
        "features": {"scenes": [SCENE]},
        "train": {"scenes": [SCENE], "seeds": [0]},
        "eval": {"datasets": {"tiny": [SCENE]}},
    }))
    return path


@pytest.fixture
def expert_npz(tmp_path_factory) -> Path:
    """A valid expert ``.npz`` of the tiny scene (made afresh for each test: the tests damage it)."""
    from pipeline import features as stage
    from socialnav.config import Params

    root = tmp_path_factory.mktemp("expert")
    ScenesFolder(root / "scenes").save(_tiny_scene())
    stage.run(Params.model_validate({"features": {"scenes": [SCENE]}}), feature_set="risk",
              scenes=root / "scenes", out=root / "features" / "risk")
    return root / "features" / "risk" / f"{SCENE}.npz"


@pytest.fixture
def readonly_dir(tmp_path) -> Iterator[Path]:
    """A folder nobody may create files in: chmod 0555, or (as root, who ignores modes) one the kernel refuses."""
    if os.geteuid() != 0:
        folder = tmp_path / "readonly"
        folder.mkdir()
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    for candidate in (Path("/sys/kernel"), Path("/proc/sys")):   # sysfs / procfs: no new files, even for root
        try:
            fd, probe = tempfile.mkstemp(dir=candidate)
        except OSError:
            yield candidate
            return
        os.close(fd)
        os.unlink(probe)
    pytest.skip("running as root and no folder refuses new files")


# ----------------------------------------------------------------------------- damaged scenes
def _zero_bytes(folder: Path) -> Path:
    path = ScenesFolder(folder).parquet(SCENE)
    path.write_bytes(b"")
    return path


def _truncated(folder: Path) -> Path:
    path = ScenesFolder(folder).parquet(SCENE)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return path


def _corrupt_json(folder: Path) -> Path:
    path = ScenesFolder(folder).metadata_path(SCENE)
    path.write_text(path.read_text()[:25])
    return path


def _fps(value):
    def damage(folder: Path) -> Path:
        path = ScenesFolder(folder).metadata_path(SCENE)
        path.write_text(json.dumps({**json.loads(path.read_text()), "fps": value}))
        return path
    return damage


SCENE_DAMAGE = {
    "zero_byte_parquet": (_zero_bytes, "cannot read the scene table"),
    "truncated_parquet": (_truncated, "cannot read the scene table"),
    "corrupt_json": (_corrupt_json, "not valid JSON"),
    "fps_zero": (_fps(0), "key 'fps': expected a positive finite number"),
    "fps_negative": (_fps(-25), "key 'fps': expected a positive finite number"),
    "fps_text": (_fps("fast"), "key 'fps': expected a positive finite number"),
}


def _stage_args(command: str, scenes: Path, tmp_path: Path, params_file: Path) -> list:
    out = tmp_path / "out"
    return {
        "dataset": ["dataset", "--name", "tiny", "--scenes", scenes, "--out", out, "--params", params_file],
        "features": ["features", "-f", "risk", "--scenes", scenes, "--out", out, "--params", params_file],
        "evaluate": ["evaluate", "--method", "straight_to_goal", "--dataset", "tiny", "--scenes", scenes,
                     "--out", out, "--params", params_file],
        "train": ["train", "--method", "irl_risk", "--seed", "0", "--scenes", scenes,
                  "--features", tmp_path / "features", "--out", out, "--params", params_file],
    }[command]


@pytest.mark.parametrize("damage", list(SCENE_DAMAGE))
@pytest.mark.parametrize("command", ["dataset", "features", "evaluate", "train"])
def test_damaged_scene_fails_in_one_line_naming_the_file(command, damage, scenes, tmp_path, params_file):
    make, says = SCENE_DAMAGE[damage]
    bad = make(scenes)
    line = _only_error_line(_cli(*_stage_args(command, scenes, tmp_path, params_file)))
    assert line.startswith(f"error: {bad}: ") and says in line, line
    assert _no_output(tmp_path / "out") and _leftovers(tmp_path) == []


@pytest.mark.parametrize("value", [np.inf, np.nan, 1e300])
def test_scene_table_with_non_finite_positions_is_rejected(value, scenes):
    folder = ScenesFolder(scenes)
    table = pd.read_parquet(folder.parquet(SCENE)).astype({"x": np.float64})
    table.loc[3, "x"] = value
    table.to_parquet(folder.parquet(SCENE), index=False)
    with pytest.raises(InputError, match=rf"{re.escape(str(folder.parquet(SCENE)))}: .*finite"):
        folder.load(SCENE)


# ----------------------------------------------------------------------------- damaged expert .npz
def _bad_crc(path: Path) -> None:
    """Rewrite the archive uncompressed and flip one byte of an array's data: only the CRC-32 can tell."""
    with zipfile.ZipFile(path) as zf:
        members = {info.filename: zf.read(info) for info in zf.infolist()}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    data = bytearray(buf.getvalue())
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        info = zf.getinfo("svf_mass.npy")
    # Local header: 30 bytes + name + extra, then the member's bytes; the last byte is array data.
    header = 30 + len(info.filename) + len(info.extra)
    data[info.header_offset + header + info.compress_size - 1] ^= 0xFF
    path.write_bytes(bytes(data))


def _npz_damage(kind: str, path: Path) -> None:
    data = path.read_bytes()
    if kind == "zero_bytes":
        path.write_bytes(b"")
    elif kind == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif kind == "truncated_tail":
        path.write_bytes(data[:-10])
    elif kind == "random_bytes":
        path.write_bytes(np.random.default_rng(0).bytes(len(data)))
    elif kind == "bad_crc":
        _bad_crc(path)
    elif kind == "directory":
        path.unlink()
        path.mkdir()
    elif kind == "missing_array":
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files if k != "svf_mass"}
        write_npz(path, arrays)
    elif kind == "inconsistent_arrays":
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        write_npz(path, {**arrays, "offsets": arrays["offsets"][:-1] * 1000})
    elif kind == "pickled_object":
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        buf = io.BytesIO()
        np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        with zipfile.ZipFile(path, "w") as zf:
            for k, v in arrays.items():
                b = io.BytesIO()
                np.save(b, v)
                zf.writestr(f"{k}.npy", b.getvalue() if k != "dim" else buf.getvalue())
    else:  # pragma: no cover
        raise AssertionError(kind)


NPZ_DAMAGE = ["zero_bytes", "truncated", "truncated_tail", "random_bytes", "bad_crc", "directory", "missing_array",
              "inconsistent_arrays", "pickled_object"]


@pytest.mark.parametrize("kind", NPZ_DAMAGE)
def test_damaged_expert_npz_is_an_input_error_naming_the_file(kind, expert_npz):
    _npz_damage(kind, expert_npz)
    with pytest.raises(InputError, match=rf"^{re.escape(str(expert_npz))}: "):
        load_expert(expert_npz)


def test_bad_crc_is_reported_as_such(expert_npz):
    _bad_crc(expert_npz)
    with pytest.raises(InputError, match="CRC"):
        load_expert(expert_npz)


@pytest.mark.parametrize("kind", ["zero_bytes", "bad_crc", "directory"])
def test_train_on_a_damaged_expert_npz_exits_2_in_one_line(kind, scenes, expert_npz, tmp_path, params_file):
    features = tmp_path / "features" / "risk"
    features.mkdir(parents=True)
    target = features / f"{SCENE}.npz"
    target.write_bytes(expert_npz.read_bytes())
    _npz_damage(kind, target)
    line = _only_error_line(_cli(*_stage_args("train", scenes, tmp_path, params_file)))
    assert line.startswith(f"error: {target}: "), line
    assert _no_output(tmp_path / "out")


# ----------------------------------------------------------------------------- damaged selected.json
def _selection(tmp_path) -> Path:
    from socialnav.artifacts import SeedChoice

    path = tmp_path / "selected.json"
    Selection(method="irl_risk", select_by="svf_diff", seeds={0: SeedChoice(3, 0.1, 0.5, "0" * 64, "fp")},
              best_seed=0).write(path)
    return path


@pytest.mark.parametrize("keep", [0, 1, 30, -2])
def test_truncated_selection_fails_naming_the_file(keep, tmp_path, scenes, params_file):
    path = _selection(tmp_path)
    text = path.read_text().rstrip("\n")
    path.write_text(text[:keep] if keep >= 0 else text[:keep])
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}: "):
        Selection.read(path, "irl_risk")
    line = _only_error_line(_cli("evaluate", "--method", "irl_risk", "--dataset", "tiny", "--scenes", scenes,
                                 "--selection", path, "--runs", tmp_path / "runs", "--out", tmp_path / "out",
                                 "--params", params_file))
    assert line.startswith(f"error: {path}: "), line


def test_json_with_a_utf8_bom_is_read(tmp_path, scenes):
    path = _selection(tmp_path)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert Selection.read(path, "irl_risk").best_seed == 0
    meta = ScenesFolder(scenes).metadata_path(SCENE)
    meta.write_bytes(b"\xef\xbb\xbf" + meta.read_bytes())
    assert ScenesFolder(scenes).load(SCENE).fps == 25.0


def test_deeply_nested_json_is_an_input_error(tmp_path):
    path = tmp_path / "selected.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputError, match=rf"^{re.escape(str(path))}: "):
        Selection.read(path)


# ----------------------------------------------------------------------------- output folders
def test_ensure_writable_dir(tmp_path, readonly_dir):
    made = ensure_writable_dir(tmp_path / "a" / "b", "the test output")
    assert made.is_dir() and list(made.iterdir()) == []
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=rf"^{re.escape(str(tmp_path / 'file'))}: .*not a folder"):
        ensure_writable_dir(tmp_path / "file", "the test output")
    with pytest.raises(InputError, match=rf"^{re.escape(str(tmp_path / 'file'))}.*: "):
        ensure_writable_dir(tmp_path / "file" / "sub", "the test output")
    with pytest.raises(InputError, match=rf"^{re.escape(str(readonly_dir))}: cannot write the test output"):
        ensure_writable_dir(readonly_dir, "the test output")
    assert _leftovers(tmp_path) == []


def _out_args(command: str, out: Path, scenes: Path, params_file: Path, tmp_path: Path, mirror: Path) -> list:
    return {
        "dataset": ["dataset", "--name", "tiny", "--scenes", scenes, "--out", out, "--params", params_file],
        "features": ["features", "-f", "risk", "--scenes", scenes, "--out", out, "--params", params_file],
        "parse": ["parse", "--raw", mirror, "--scene", "uni_examples", "--out", out, "--params", params_file],
        "fetch": ["fetch", "--mirror", mirror, "--out", out, "--params", _uni_params(tmp_path)],
    }[command]


def _uni_params(tmp_path: Path) -> Path:
    """params.yaml whose registry is uni_examples alone (the smallest raw file)."""
    path = tmp_path / "uni.yaml"
    path.write_text(yaml.safe_dump({
        "data": {"scenes": {"uni_examples": {"format": "vsp", "file": "uni_examples.vsp"}}, "download": False},
        "features": {"scenes": ["uni_examples"]}, "train": {"scenes": ["uni_examples"]},
        "eval": {"datasets": {"uni": ["uni_examples"]}}}))
    return path


OUT_COMMANDS = ["dataset", "features", "parse", "fetch"]


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_out_that_is_a_file_exits_2_naming_it(command, tmp_path, scenes, params_file, mirror):
    out = tmp_path / "out"
    out.write_text("not a folder")
    result = _cli(*_out_args(command, out, scenes, params_file, tmp_path, mirror))
    # parse reads and checks every raw file (its progress bar on stderr) before it looks at the output folder
    line = error_line(result) if command == "parse" else _only_error_line(result)
    assert line.startswith(f"error: {out}: ") and "not a folder" in line, line
    assert out.read_text() == "not a folder" and _leftovers(tmp_path) == []


@pytest.mark.parametrize("command", OUT_COMMANDS)
def test_read_only_out_exits_2_naming_it(command, tmp_path, scenes, params_file, mirror, readonly_dir):
    out = readonly_dir / "out" if command == "dataset" else readonly_dir
    result = _cli(*_out_args(command, out, scenes, params_file, tmp_path, mirror))
    line = error_line(result)
    assert line.startswith(f"error: {readonly_dir}: cannot write "), line
    assert _leftovers(tmp_path) == []


def test_fetch_with_a_folder_where_the_raw_file_goes_exits_2(tmp_path, mirror):
    out = tmp_path / "raw"
    (out / "uni_examples.vsp").mkdir(parents=True)
    line = _only_error_line(_cli("fetch", "--mirror", mirror, "--out", out, "--params", _uni_params(tmp_path)))
    assert line.startswith(f"error: {out / 'uni_examples.vsp'}: ") and "expected a file" in line, line
    assert (out / "uni_examples.vsp").is_dir() and _leftovers(tmp_path) == []


def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_full_disk_while_writing_features_exits_2_without_partial_files(tmp_path, scenes, params_file, monkeypatch):
    monkeypatch.setattr(np.lib.format, "write_array", _enospc)
    out = tmp_path / "out"
    line = error_line(_cli(*_out_args("features", out, scenes, params_file, tmp_path, None)))
    assert line == f"error: {out / (SCENE + '.npz')}: No space left on device"
    assert _leftovers(tmp_path) == [] and not (out / f"{SCENE}.npz").exists()


def test_full_disk_while_writing_scenes_exits_2_without_partial_files(tmp_path, params_file, mirror, monkeypatch):
    def full(self, path, *args, **kwargs):
        Path(path).write_bytes(b"PAR1 half")    # a half-written file, then the disk is full
        raise OSError(errno.ENOSPC, "Error writing bytes to file. Detail: [errno 28] No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", full)
    out = tmp_path / "scenes_out"
    line = error_line(_cli(*_out_args("parse", out, tmp_path, params_file, tmp_path, mirror)))
    assert line == f"error: {out / 'uni_examples.parquet'}: No space left on device"
    assert _leftovers(tmp_path) == [] and not (out / "uni_examples.parquet").exists()


def test_full_disk_while_copying_a_dataset_exits_2_without_partial_output(tmp_path, scenes, params_file,
                                                                          monkeypatch):
    import shutil

    monkeypatch.setattr(shutil, "copyfile", _enospc)
    out = tmp_path / "out"
    line = error_line(_cli(*_out_args("dataset", out, scenes, params_file, tmp_path, None)))
    assert re.fullmatch(rf"error: {re.escape(str(out))}(/{SCENE}\.parquet)?: No space left on device", line), line
    assert _leftovers(tmp_path) == [] and not out.exists()


def test_a_checkpoint_written_to_a_really_full_disk_is_a_clean_error(tmp_path, capsys, monkeypatch):
    """No simulation: the temporary is /dev/full, where every write fails with ENOSPC."""
    import torch

    from socialnav.rl.checkpoint import save_checkpoint

    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    mkstemp = tempfile.mkstemp

    def on_full_disk(*args, **kwargs):
        fd, tmp = mkstemp(*args, **kwargs)
        os.unlink(tmp)
        os.symlink("/dev/full", tmp)
        return fd, tmp

    monkeypatch.setattr(tempfile, "mkstemp", on_full_disk)   # the stdlib module every writer calls
    path = tmp_path / "checkpoints" / "iter_3.pt"
    with pytest.raises(typer.Exit) as exc:
        _run(save_checkpoint, path, {"policy": torch.zeros(1000)})
    assert exc.value.exit_code == 2
    assert capsys.readouterr().err.strip() == f"error: {path}: No space left on device"
    assert _leftovers(tmp_path) == [] and not path.exists()


def test_checkpoint_on_a_full_disk_is_a_clean_error(tmp_path, monkeypatch, capsys):
    import torch

    from socialnav.rl.checkpoint import save_checkpoint

    monkeypatch.setattr(os, "replace", _enospc)   # whichever way it writes, its rename meets a full disk
    monkeypatch.setattr(Path, "write_bytes", _enospc)
    path = tmp_path / "checkpoints" / "iter_3.pt"
    with pytest.raises(typer.Exit):
        _run(save_checkpoint, path, {"policy": torch.zeros(10)})
    assert capsys.readouterr().err.strip() == f"error: {path}: No space left on device"
    assert _leftovers(tmp_path) == [] and not path.exists()


def test_other_runtime_errors_are_not_swallowed():
    def boom():
        raise RuntimeError("a bug, not a disk")

    with pytest.raises(RuntimeError, match="a bug"):
        _run(boom)


@pytest.mark.parametrize("err", [errno.EROFS, errno.EACCES, errno.ENOSPC])
def test_run_turns_os_errors_into_one_line(err, tmp_path, capsys):
    def write():
        raise OSError(err, os.strerror(err), str(tmp_path / "x.json"))

    with pytest.raises(typer.Exit):
        _run(write)
    assert capsys.readouterr().err.strip() == f"error: {tmp_path / 'x.json'}: {os.strerror(err)}"


# ----------------------------------------------------------------------------- the real command
def _socialnav(*args, cwd: Path) -> subprocess.CompletedProcess:
    command = [sys.executable, "-c", "from pipeline.cli import main; main()", *map(str, args)]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "NO_COLOR": "1"})


def test_subprocess_zero_byte_scene_prints_one_line_and_exits_2(tmp_path, scenes, params_file):
    bad = _zero_bytes(scenes)
    proc = _socialnav("features", "-f", "risk", "--scenes", scenes, "--out", tmp_path / "out", "--params",
                      params_file, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert re.fullmatch(rf"error: {re.escape(str(bad))}: cannot read the scene table[^\n]*\n", proc.stderr), proc.stderr
    assert not (tmp_path / "out").exists()


def test_subprocess_zero_byte_expert_npz_prints_one_line_not_aborted(tmp_path, scenes, params_file):
    target = tmp_path / "features" / "risk" / f"{SCENE}.npz"
    target.parent.mkdir(parents=True)
    target.write_bytes(b"")
    proc = _socialnav(*_stage_args("train", scenes, tmp_path, params_file), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert re.fullmatch(rf"error: {re.escape(str(target))}: [^\n]*\n", proc.stderr), proc.stderr
    assert "Aborted" not in proc.stderr and _no_output(tmp_path / "out")
