"""Get every registered scene's raw file (``data.scenes``), verified by its full sha256 when it is pinned.

Sources, first that has the file with the right hash wins (docs/scenes.md):

1. already in the output folder (as ``<scene>.vsp`` / ``<scene>.txt``);
2. the registry entry's ``file``: an absolute path, a path relative to the working directory,
   or a file name in the local mirror folder (the ``mirror`` argument, else the
   ``SOCIALNAV_DATA_MIRROR`` environment variable, else ``params.data.mirror``);
3. the entry's ``url``, only if ``params.data.download``.

A scene without a ``sha256`` pin is accepted from the first source that has it (a local file
is preferred to an earlier copy, so an edited file is picked up); its digest is reported and
recorded by `parse` in ``<scene>.json``. Copies go to a temporary file beside the target and are
renamed into place only after the hash matched, so a file with the wrong bytes is never left in
the output folder. When some files have no working source, one InputError lists all of them and
the ways to supply them. The downloader is an argument, so tests never touch the network.
"""

from __future__ import annotations

import http.client
import os
import shutil
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from socialnav.config import SceneSource
from socialnav.errors import InputError
from socialnav.io import atomic_path, sha256_file

MIRROR_ENV = "SOCIALNAV_DATA_MIRROR"
DOWNLOAD_TIMEOUT_S = 20.0

# downloader(url, destination): write the body of ``url`` to ``destination`` or raise OSError.
Downloader = Callable[[str, Path], None]


def raw_name(scene: str, source: SceneSource) -> str:
    """File name of a scene's raw copy in the fetch output folder: ``<scene>.vsp`` or ``<scene>.txt``."""
    return f"{scene}{source.suffix}"


def urllib_download(url: str, dest: Path, timeout: float = DOWNLOAD_TIMEOUT_S) -> None:
    """Default downloader: HTTP GET with a short timeout."""
    with urllib.request.urlopen(url, timeout=timeout) as response, open(dest, "wb") as f:
        shutil.copyfileobj(response, f)


def resolve_mirror(mirror: str | Path | None, config_mirror: str | None) -> Path | None:
    """The mirror folder: the argument, else ``$SOCIALNAV_DATA_MIRROR``, else ``params.data.mirror``."""
    for candidate in (mirror, os.environ.get(MIRROR_ENV) or None, config_mirror):
        if candidate:
            return Path(candidate).expanduser()
    return None


@dataclass(frozen=True)
class Fetched:
    """Where one scene's file came from.

    Attributes:
        scene: scene name.
        path: the file in the output folder.
        source: ``out`` (already there), ``file`` (the registered local path), ``mirror`` or ``url``.
        origin: the file or URL copied from (the path itself for ``out``).
        sha256: its digest (verified against the pin when ``pinned``).
        pinned: whether the registry pins the digest.
    """

    scene: str
    path: Path
    source: str
    origin: str
    sha256: str
    pinned: bool


class _Mismatch(Exception):
    """A copied file whose hash is not the pinned one (aborts the atomic copy)."""


def _copy_verified(write: Callable[[Path], object], target: Path, expected: str | None) -> str:
    """Write to a temporary file beside ``target``; rename it into place only if its hash matches (if pinned)."""
    with atomic_path(target) as tmp:
        write(tmp)
        got = sha256_file(tmp)
        if expected is not None and got != expected:
            raise _Mismatch(f"sha256 {got[:16]}… instead of {expected[:16]}…")
    return got


def local_candidates(source: SceneSource, mirror: Path | None) -> list[tuple[str, Path]]:
    """``[(label, path)]`` where the registered ``file`` may be: as given (absolute or relative), then in the mirror."""
    if source.file is None:
        return []
    path = Path(source.file).expanduser()
    out = [("file", path)]
    if not path.is_absolute() and mirror is not None:
        out.append(("mirror", mirror / path))
    return out


def fetch_scene(
    scene: str,
    source: SceneSource,
    out: Path,
    *,
    mirror: Path | None,
    download: bool,
    downloader: Downloader = urllib_download,
) -> tuple[Fetched | None, list[str]]:
    """Get one scene's raw file into ``out``. Returns the result (None if no source worked) and what was tried."""
    expected = source.sha256
    target = out / raw_name(scene, source)
    tried: list[str] = []
    pinned = expected is not None
    if target.exists() and not target.is_file():
        raise InputError(f"{target}: is a folder (or another non-file) where the raw file of scene {scene} goes; "
                         "expected a file or nothing there (remove it)")
    if target.is_file() and expected is not None:   # pinned
        got = sha256_file(target)
        if got == expected:
            return Fetched(scene, target, "out", str(target), got, pinned), tried
        # A wrong file must not stay in out: parse would reject it, and it would hide the real one.
        target.unlink()
        tried.append(f"{target}: sha256 {got[:16]}… instead of {expected[:16]}… (removed)")
    for label, src in local_candidates(source, mirror):
        if src.is_file():
            try:
                got = _copy_verified(partial(shutil.copyfile, src), target, expected)
                return Fetched(scene, target, label, str(src), got, pinned), tried
            except _Mismatch as e:
                tried.append(f"{src}: {e}")
        else:
            tried.append(f"{src}: not found")
    if source.file is not None and not Path(source.file).is_absolute() and mirror is None:
        tried.append(f"no mirror folder set (--mirror, ${MIRROR_ENV} or data.mirror)")
    if target.is_file() and not pinned:
        got = sha256_file(target)   # an unpinned earlier copy, its registered file gone: keep it
        return Fetched(scene, target, "out", str(target), got, pinned), tried
    if source.url is not None:
        url = source.url
        if download:
            try:
                got = _copy_verified(lambda tmp: downloader(url, tmp), target, expected)
                return Fetched(scene, target, "url", source.url, got, pinned), tried
            except _Mismatch as e:
                tried.append(f"{source.url}: {e}")
            except (OSError, http.client.HTTPException) as e:  # URLError, HTTPError and timeouts are OSErrors
                tried.append(f"{source.url}: download failed ({e})")
        else:
            tried.append("download disabled (data.download: false)")
    return None, tried


def fetch_scenes(
    sources: dict[str, SceneSource],
    out: str | Path,
    *,
    mirror: Path | None,
    download: bool,
    downloader: Downloader = urllib_download,
) -> list[Fetched]:
    """Get every registered scene's raw file into ``out``; one InputError lists all that failed."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done: list[Fetched] = []
    missing: list[tuple[str, list[str]]] = []
    for scene, source in sources.items():
        result, tried = fetch_scene(scene, source, out, mirror=mirror, download=download, downloader=downloader)
        if result is None:
            missing.append((scene, tried))
        else:
            done.append(result)
    if missing:
        lines = [f"{len(missing)} raw file(s) missing, no source had them"
                 + (" with the pinned sha256:" if any(sources[s].sha256 for s, _ in missing) else ":")]
        for scene, tried in missing:
            pin = sources[scene].sha256
            lines.append(f"  {raw_name(scene, sources[scene])} (data.scenes.{scene}"
                         + (f", sha256 {pin})" if pin else ", unpinned)"))
            lines += [f"    tried {t}" for t in tried]
        lines += [
            "Provide them in one of these ways:",
            f"  - set {MIRROR_ENV}=/path/to/folder containing the registered files,",
            "  - or set data.mirror in params.yaml (or pass --mirror), or fix data.scenes.<scene>.file,",
            f"  - or copy the files into {out}/ yourself,",
            "  - or allow the download (data.download: true) on a machine with internet access.",
        ]
        raise InputError("\n".join(lines))
    return done
