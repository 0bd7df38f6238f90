"""constraints.txt, the lock that `make setup` installs through, agrees with pyproject.toml and the venv."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = ("dev", "gym", "sb3")      # what `make setup` installs besides the package


def _lock() -> dict[str, Version]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            req = Requirement(line)
            (spec,) = req.specifier
            assert spec.operator == "==", f"constraints.txt: {line!r} is not an exact pin"
            pins[canonicalize_name(req.name)] = Version(spec.version)
    return pins


def _requirements() -> list[Requirement]:
    """pyproject.toml's dependencies and those of the extras `make setup` installs (from the installed metadata)."""
    reqs = [Requirement(r) for r in metadata.requires("socialnav") or []]
    return [r for r in reqs if r.marker is None or any(r.marker.evaluate({"extra": e}) for e in EXTRAS)]


def test_every_requirement_is_locked_within_its_bounds():
    lock = _lock()
    for req in _requirements():
        name = canonicalize_name(req.name)
        assert name in lock, f"{req} is not in constraints.txt (make lock)"
        assert req.specifier.contains(lock[name], prereleases=True), f"locked {name}=={lock[name]} breaks {req}"


def test_torch_is_pinned_without_a_local_label():
    assert _lock()["torch"] == Version("2.13.0")   # matches the CPU wheel 2.13.0+cpu and PyPI's build alike


def test_the_venv_follows_the_lock():
    drift = {}
    for name, pinned in _lock().items():
        try:
            installed = Version(metadata.version(name))
        except metadata.PackageNotFoundError:
            continue      # not needed on this platform or Python version
        if Version(installed.public) != pinned:
            drift[name] = f"installed {installed}, locked {pinned}"
    assert not drift, f"the venv is not what constraints.txt pins (make setup): {drift}"
