"""Stage `fetch`: get the raw file of every scene in the registry (params.data.scenes) into ``out``.

Each file is sha256-verified when the registry pins it; an unpinned file is accepted and its
digest printed (and recorded by `parse` in ``<scene>.json``).
"""

from __future__ import annotations

from pathlib import Path

from socialnav.config import Params
from socialnav.data.fetch import Downloader, Fetched, fetch_scenes, resolve_mirror, urllib_download
from socialnav.io import ensure_writable_dir


def run(params: Params, out: Path, mirror: Path | None = None,
        downloader: Downloader = urllib_download) -> list[Fetched]:
    """Fetch every registered scene into ``out``; print where each came from.

    ``mirror`` overrides ``$SOCIALNAV_DATA_MIRROR`` and ``params.data.mirror``; ``downloader``
    is injectable so tests never reach the network.
    """
    cfg = params.data
    ensure_writable_dir(out, "the raw files")
    folder = resolve_mirror(mirror, cfg.mirror)
    fetched = fetch_scenes(dict(cfg.scenes), Path(out), mirror=folder, download=cfg.download, downloader=downloader)
    for f in fetched:
        pin = "sha256 verified" if f.pinned else "UNPINNED, sha256 recorded"
        print(f"{f.scene:<14} {f.source:<6} {f.origin}  {pin} {f.sha256[:16]}…")
    unpinned = [f.scene for f in fetched if not f.pinned]
    if unpinned:
        print(f"note: {unpinned} have no sha256 pin in data.scenes; add the digest above to pin them "
              "(a pinned file is checked on every fetch and parse)")
    return fetched
