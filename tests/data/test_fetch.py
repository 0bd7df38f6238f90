"""fetch: out folder, then the registered file / mirror, then the pinned URL; full sha256; atomic copies;
one error listing every gap; unpinned user files accepted with their digest.

The network is never used: ``offline`` (tests/data/conftest.py) makes urlopen fail the test.
"""

from __future__ import annotations

import io
import os
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from pipeline import fetch as stage
from socialnav.config import DataConfig, Params, SceneSource, default_registry
from socialnav.data.fetch import MIRROR_ENV, fetch_scenes, resolve_mirror, sha256_file, urllib_download
from socialnav.errors import InputError

REGISTRY = default_registry()   # the six UCY .vsp files and ETH's two obsmat files
SCENES = tuple(REGISTRY)
SHA256 = {name: src.sha256 for name, src in REGISTRY.items()}


def raw_name(scene: str) -> str:
    """The raw copy's name in data/raw (``<scene>.vsp`` or ``<scene>.txt``)."""
    return f"{scene}{REGISTRY[scene].suffix}"


def pinned_url(scene: str) -> str:
    return REGISTRY[scene].url


def _ucy(*names: str) -> dict[str, SceneSource]:
    return {n: REGISTRY[n] for n in names}


def _params(scenes: list[str] | None = None, **data) -> Params:
    if scenes is not None:
        data["scenes"] = _ucy(*scenes)
        return Params.model_validate({"data": data, "features": {"scenes": scenes[:1]},
                                      "train": {"scenes": scenes[:1]}, "eval": {"datasets": {"d": scenes[:1]}}})
    return Params(data=DataConfig(**data))


class FakeDownloader:
    """Serves files from a folder (keyed by the pinned URL), or fails; records the URLs asked for."""

    def __init__(self, folder: Path | None = None, payload: bytes | None = None, error: Exception | None = None):
        self.folder, self.payload, self.error = folder, payload, error
        self.urls: list[str] = []

    def __call__(self, url: str, dest: Path) -> None:
        self.urls.append(url)
        if self.error is not None:
            raise self.error
        if self.payload is not None:
            dest.write_bytes(self.payload)
            return
        scene = next(s for s in SCENES if pinned_url(s) == url)
        dest.write_bytes((self.folder / REGISTRY[scene].file).read_bytes())


def _listing(folder: Path) -> list[str]:
    """Every entry of a folder, temporary files included."""
    return sorted(os.listdir(folder)) if folder.exists() else []


def test_pinned_urls():
    assert pinned_url("students001") == ("https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/"
                                         "datasets/UCY/students01/annotation.vsp")
    assert pinned_url("crowds_zara02").endswith("/UCY/zara02/annotation.vsp")
    assert pinned_url("uni_examples").endswith("/UCY/uni_examples/annotation.vsp")
    assert pinned_url("seq_eth") == ("https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/"
                                     "datasets/ETH/seq_eth/obsmat.txt")
    assert pinned_url("seq_hotel").endswith("/ETH/seq_hotel/obsmat.txt")
    assert all(len(h) == 64 for h in SHA256.values()) and len(SCENES) == 8


def test_from_mirror_then_out(tmp_path, mirror, capsys):
    out = tmp_path / "raw"
    fetched = stage.run(_params(download=False), out=out, mirror=mirror)
    assert [f.source for f in fetched] == ["mirror"] * 8
    assert _listing(out) == sorted(raw_name(s) for s in SCENES)
    assert all(sha256_file(out / raw_name(s)) == SHA256[s] for s in SCENES)
    assert "students003    mirror" in capsys.readouterr().out
    mtime = (out / "students003.vsp").stat().st_mtime_ns
    again = stage.run(_params(download=False), out=out, mirror=None)  # no mirror needed any more
    assert [f.source for f in again] == ["out"] * 8
    assert (out / "students003.vsp").stat().st_mtime_ns == mtime


def test_only_params_scenes(tmp_path, mirror):
    out = tmp_path / "raw"
    stage.run(_params(scenes=["uni_examples", "crowds_zara01"], download=False), out=out, mirror=mirror)
    assert _listing(out) == ["crowds_zara01.vsp", "uni_examples.vsp"]


def test_mirror_precedence(tmp_path, monkeypatch):
    arg, env, cfg = tmp_path / "arg", tmp_path / "env", str(tmp_path / "cfg")
    assert resolve_mirror(None, None) is None
    assert resolve_mirror(None, cfg) == Path(cfg)
    monkeypatch.setenv(MIRROR_ENV, str(env))
    assert resolve_mirror(None, cfg) == env
    assert resolve_mirror(arg, cfg) == arg


def test_env_mirror_used_by_stage(tmp_path, mirror, monkeypatch):
    monkeypatch.setenv(MIRROR_ENV, str(mirror))
    fetched = stage.run(_params(scenes=["uni_examples"], download=False, mirror=str(tmp_path / "nowhere")),
                        out=tmp_path / "raw", mirror=None)
    assert fetched[0].source == "mirror" and fetched[0].origin == str(mirror / "uni_examples.vsp")


def test_bad_mirror_file_never_reaches_out(tmp_path):
    bad = tmp_path / "mirror"
    bad.mkdir()
    (bad / "students003.vsp").write_text("1 - the number of splines\r\n")
    out = tmp_path / "raw"
    with pytest.raises(InputError) as err:
        fetch_scenes(_ucy("students003"), out, mirror=bad, download=False)
    msg = str(err.value)
    assert "students003.vsp" in msg and "sha256" in msg and "download disabled" in msg
    assert _listing(out) == []  # no copy, no temporary file


def test_wrong_file_in_out_is_replaced(tmp_path, mirror):
    out = tmp_path / "raw"
    out.mkdir()
    (out / "uni_examples.vsp").write_text("not the file")
    fetched = fetch_scenes(_ucy("uni_examples"), out, mirror=mirror, download=False)
    assert fetched[0].source == "mirror" and sha256_file(out / "uni_examples.vsp") == SHA256["uni_examples"]


def test_wrong_file_in_out_is_removed_when_no_source(tmp_path):
    out = tmp_path / "raw"
    out.mkdir()
    (out / "uni_examples.vsp").write_text("not the file")
    with pytest.raises(InputError, match="removed"):
        fetch_scenes(_ucy("uni_examples"), out, mirror=None, download=False)
    assert _listing(out) == []


def test_download_with_injected_downloader(tmp_path, mirror):
    out = tmp_path / "raw"
    fake = FakeDownloader(folder=mirror)
    fetched = stage.run(_params(scenes=["students001", "crowds_zara03"]), out=out, mirror=tmp_path / "empty",
                        downloader=fake)
    assert [f.source for f in fetched] == ["url", "url"]
    assert fake.urls == [pinned_url("students001"), pinned_url("crowds_zara03")]
    assert sha256_file(out / "students001.vsp") == SHA256["students001"]


def test_downloaded_file_with_wrong_hash_is_discarded(tmp_path):
    out = tmp_path / "raw"
    fake = FakeDownloader(payload=b"<html>rate limited</html>")
    with pytest.raises(InputError, match="sha256"):
        fetch_scenes(_ucy("students003"), out, mirror=None, download=True, downloader=fake)
    assert fake.urls == [pinned_url("students003")]
    assert _listing(out) == []


def test_no_download_when_disabled(tmp_path):
    fake = FakeDownloader(error=AssertionError("must not be called"))
    with pytest.raises(InputError):
        fetch_scenes(_ucy("students003"), tmp_path / "raw", mirror=None, download=False, downloader=fake)
    assert fake.urls == []


def test_one_error_lists_every_missing_file(tmp_path):
    out = tmp_path / "raw"
    fake = FakeDownloader(error=urllib.error.URLError("no route to host"))
    with pytest.raises(InputError) as err:
        stage.run(_params(), out=out, mirror=tmp_path / "empty_mirror", downloader=fake)
    msg = str(err.value)
    assert msg.startswith("8 raw file(s) missing")
    for scene in SCENES:
        assert f"{raw_name(scene)} (data.scenes.{scene}, sha256 {SHA256[scene]})" in msg
    assert "no route to host" in msg and "not found" in msg
    assert MIRROR_ENV in msg and "data.mirror" in msg and f"copy the files into {out}" in msg
    assert len(fake.urls) == 8


def test_a_user_file_without_a_pin_is_accepted_and_its_digest_reported(tmp_path, capsys):
    mine = tmp_path / "my_walk.txt"
    mine.write_text("0 1 0.0 0.0\n10 1 0.4 0.0\n")
    params = Params.model_validate({"data": {"scenes": {"mine": {"format": "social_gan", "file": str(mine)}},
                                             "download": False},
                                    "features": {"scenes": ["mine"]}, "train": {"scenes": ["mine"]},
                                    "eval": {"datasets": {"mine": ["mine"]}}})
    (f,) = stage.run(params, out=tmp_path / "raw", mirror=None)
    assert (f.source, f.pinned, f.path.name) == ("file", False, "mine.txt")
    assert f.sha256 == sha256_file(mine) and (tmp_path / "raw" / "mine.txt").read_bytes() == mine.read_bytes()
    out = capsys.readouterr().out
    assert "UNPINNED" in out and "['mine'] have no sha256 pin" in out
    mine.write_text("0 1 0.0 0.0\n10 1 0.8 0.0\n")          # an edited unpinned file is picked up again
    (f,) = stage.run(params, out=tmp_path / "raw", mirror=None)
    assert f.source == "file" and (tmp_path / "raw" / "mine.txt").read_bytes() == mine.read_bytes()


def test_a_registered_file_that_does_not_exist_is_named(tmp_path):
    src = SceneSource(format="obsmat", file=str(tmp_path / "eth" / "obsmat.txt"))
    with pytest.raises(InputError) as err:
        fetch_scenes({"eth": src}, tmp_path / "raw", mirror=None, download=True)
    msg = str(err.value)
    assert "eth.txt (data.scenes.eth, unpinned)" in msg and f"tried {tmp_path / 'eth' / 'obsmat.txt'}: not found" in msg
    assert _listing(tmp_path / "raw") == []


def test_default_downloader_uses_pinned_url_and_short_timeout(tmp_path, mirror, monkeypatch):
    calls = []
    body = (mirror / "uni_examples.vsp").read_bytes()

    def fake_urlopen(url, timeout):
        calls.append((url, timeout))
        return io.BytesIO(body)

    monkeypatch.setattr(urllib.request, "urlopen", fake_urlopen)
    fetched = fetch_scenes(_ucy("uni_examples"), tmp_path / "raw", mirror=None, download=True)
    assert fetched[0].source == "url"
    assert calls == [(pinned_url("uni_examples"), pytest.approx(20.0))]
    assert urllib_download.__defaults__ == (20.0,)
