"""``data``: the scene registry (pinned UCY and ETH sources) and how raw files become scenes."""

from __future__ import annotations

import warnings
from typing import Literal

from pydantic import Field, model_validator

from socialnav.config.base import MAX_FPS, MAX_LIST, SceneName, Section

# The six UCY scenes of the default scene registry (docs/method.md §1): name -> (OpenTraj folder, sha256 of the .vsp).
UCY_PINS = {
    "students001": ("students01", "9336fb77b6962caf5fa10eaece13c302c6012033558e41f7e07e33213b8c7b0d"),
    "students003": ("students03", "4bdb5ce1bbeccc66c74aa35e2fbd0e1ecc0bdc650d7f5382e704cc07cbb47838"),
    "crowds_zara01": ("zara01", "20ddd7a32b249315cdb9420dee07ed61ff2068f7032406dbf9fdf5725c2dc739"),
    "crowds_zara02": ("zara02", "e8498fa91f3d83785ff3a767800b868a6abde82a49711a6a35c516890f281861"),
    "crowds_zara03": ("zara03", "aa0b3dfa51f763f7ddd1645ffc8963a4ec40419b028f4f35b58863ccbfb932c3"),
    "uni_examples": ("uni_examples", "77b1bce56a629482af5b4cca53f1ac1b13a4c6358509bd5a65bea155dbc57296"),
}
UCY_SCENES = tuple(UCY_PINS)
# ETH's two scenes (BIWI walking pedestrians, obsmat in metres at 2.5 Hz): name -> (OpenTraj folder, video fps of the
# frame indices, sha256 of obsmat.txt). The mirror holds them as <name>_obsmat.txt.
ETH_PINS = {
    "seq_eth": ("seq_eth", 15.0, "d452ae2185ecb1164c2fdf31e75f6236f4c2ffc02c751a6b2ae921740cbc60d1"),
    "seq_hotel": ("seq_hotel", 25.0, "2b8577595204a6b780b80258fd50da35adb7293e3e06ad6f8e1b60965e7dde6e"),
}
ETH_SCENES = tuple(ETH_PINS)
OPENTRAJ_URL = "https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/UCY/{dir}/annotation.vsp"
OPENTRAJ_ETH_URL = "https://raw.githubusercontent.com/crowdbotp/OpenTraj/master/datasets/ETH/{dir}/obsmat.txt"
SCENE_FORMATS = ("vsp", "social_gan", "obsmat")

class PixelToMetre(Section):
    """Fixed affine map from .vsp pixels (origin at image centre, y up) to metres."""

    x_scale: float = Field(0.02104651, ge=1e-5, le=10.0, description="metres per pixel in x, 1e-5 .. 10 (UCY: "
                           "0.021; beyond, a scene collapses to a point or leaves the range of float32)")
    x_offset: float = Field(360.0, ge=-1e5, le=1e5, description="pixels added to x before scaling, |x| <= 1e5")
    y_scale: float = Field(0.02386598, ge=1e-5, le=10.0, description="metres per pixel in y, 1e-5 .. 10")
    y_offset: float = Field(288.0, ge=-1e5, le=1e5, description="pixels added to y before scaling, |y| <= 1e5")


class SceneSource(Section):
    """One registered scene: where its raw file comes from and how to read it (``data.scenes.<name>``).

    Sources, first that has the file wins (each checked against ``sha256`` when it is set):
    ``data/raw/``, then ``file`` (an absolute path, a path relative to the working directory,
    or a file name looked up in the data mirror), then ``url`` (when ``data.download``).
    """

    format: Literal["vsp", "social_gan", "obsmat"] = Field(
        ..., description="vsp: UCY splines in pixels (25 fps); social_gan: 'frame ped x y' in metres; obsmat: ETH "
        "'frame ped x z y vx vz vy' in metres")
    file: str | None = Field(None, min_length=1, max_length=4096, description="local file: absolute, relative to "
                             "the working directory, or a name in the data mirror")
    url: str | None = Field(None, min_length=1, max_length=4096, description="pinned public URL (used when no "
                            "local copy has the file)")
    sha256: str | None = Field(None, pattern=r"^[0-9a-f]{64}$", description="full sha256 of the file (null: "
                               "accepted unpinned, its sha256 recorded in <scene>.json)")
    video_fps: float = Field(25.0, ge=1.0, le=MAX_FPS, description="frames per second of the file's frame "
                             "indices, 1 .. 1000")
    frame_step: int | None = Field(None, ge=1, le=10_000, description="text formats: video frames between "
                                   "annotated rows, 1 .. 10000; rows off that step are errors (null: any); "
                                   "<scene>.json records the spacing measured in the file either way")
    pixel_to_metre: PixelToMetre | None = Field(None, description="vsp: pixel -> metre map (null: UCY's)")

    @model_validator(mode="after")
    def _consistent(self) -> SceneSource:
        if self.file is None and self.url is None:
            raise ValueError("give file or url (or both)")
        if self.format == "vsp" and self.frame_step is not None:
            raise ValueError("frame_step is for frame-indexed text formats, not vsp")
        if self.format != "vsp" and self.pixel_to_metre is not None:
            raise ValueError(f"pixel_to_metre is for vsp (pixels); {self.format} files are in metres")
        return self

    @property
    def suffix(self) -> str:
        """Extension of the raw copy in ``data/raw``."""
        return ".vsp" if self.format == "vsp" else ".txt"

    @property
    def metres(self) -> PixelToMetre:
        """The pixel -> metre map of a vsp scene."""
        return self.pixel_to_metre or PixelToMetre()


def ucy_registry() -> dict[str, SceneSource]:
    """The six UCY .vsp files, pinned (mirror file name, OpenTraj URL, sha256)."""
    return {name: SceneSource(format="vsp", file=f"{name}.vsp", url=OPENTRAJ_URL.format(dir=folder), sha256=sha)
            for name, (folder, sha) in UCY_PINS.items()}


def eth_registry() -> dict[str, SceneSource]:
    """ETH's two obsmat files, pinned (mirror file name ``<name>_obsmat.txt``, OpenTraj URL, sha256, video fps)."""
    return {name: SceneSource(format="obsmat", file=f"{name}_obsmat.txt", url=OPENTRAJ_ETH_URL.format(dir=folder),
                              sha256=sha, video_fps=fps)
            for name, (folder, fps, sha) in ETH_PINS.items()}


def default_registry() -> dict[str, SceneSource]:
    """The default registry (``data.scenes``): the six UCY scenes, then ETH's two."""
    return ucy_registry() | eth_registry()


class DataConfig(Section):
    """The scene registry and how raw files become scenes at ``fps`` (docs/method.md §1)."""

    scenes: dict[SceneName, SceneSource] = Field(
        default_factory=default_registry, min_length=1, max_length=MAX_LIST,
        description="scene registry: name -> source (fetch + parse all); names: NAME_PATTERN")
    mirror: str | None = Field(None, min_length=1, max_length=4096, description="local folder with the raw files; "
                               "the SOCIALNAV_DATA_MIRROR environment variable takes precedence")
    download: bool = Field(True, description="fall back to the pinned public URLs")
    interpolation: Literal["linear", "pchip"] = "linear"
    min_control_points: int = Field(4, ge=2, le=1000, description="vsp splines with fewer control points are "
                                    "dropped, 2 .. 1000 (counted in <scene>.json)")
    min_track_rows: int = Field(2, ge=2, le=1000, description="text formats (social_gan, obsmat): pedestrians "
                                "with fewer rows are dropped, 2 .. 1000 (counted in <scene>.json; one row cannot "
                                "be interpolated)")
    max_gap_s: float = Field(120.0, gt=0, le=1e5, description="s: a pedestrian's track is split where two "
                             "consecutive samples (rows, control points) are further apart in time, so someone "
                             "who reappears is not interpolated as if they had walked (the pieces are new "
                             "pedestrians, counted in <scene>.json). UCY's longest gap: 110.8 s (crowds_zara02, "
                             "someone standing still)")
    max_speed: float = Field(5.0, gt=0, le=1000, description="m/s: faster motion between consecutive samples is "
                             "reported as implausible (a warning; count and maximum in <scene>.json); UCY's "
                             "fastest: 3.2 m/s")
    fps: float = Field(25.0, ge=1.0, le=MAX_FPS, description="frames per second of the resampled scenes, 1 .. 1000")

    @model_validator(mode="after")
    def _one_file_once(self) -> DataConfig:
        seen: dict[str, str] = {}
        for name, src in self.scenes.items():
            for key in (src.sha256, src.file):
                if key and key in seen and seen[key] != name:
                    warnings.warn(f"data.scenes: {name!r} and {seen[key]!r} register the same file ({key})",
                                  UserWarning, stacklevel=2)
                elif key:
                    seen[key] = name
        return self
