"""The embedded world's object catalogue (``world.yaml``): schema, loading, instance sampling.

The catalogue is data: which categories exist, the primitive parts each is built
of, and the colours and textures its instances draw from. Sampling an instance
turns a category into concrete geometry and materials, deterministically from a
seeded generator.
"""

from __future__ import annotations

import colorsys
import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from robotio.yamlfile import StrictModel, load_yaml_model
from vision.datasets.layout import WASHINGTON_CATEGORIES
from vision.datasets.render import Part, rotation

__all__ = ["CATALOGUE_PATH", "Catalogue", "CategorySpec", "InstanceModel", "Material", "load_catalogue",
           "sample_instance"]

CATALOGUE_PATH = Path(__file__).with_name("world.yaml")

Texture = Literal["plain", "blotch", "speckle", "stripes", "vstripes", "band", "checker", "grid", "dots", "noise"]
Vec3 = tuple[float, float, float]


def _hex_colour(text: str) -> tuple[float, float, float]:
    value = text.lstrip("#")
    if len(value) != 6 or any(c not in "0123456789abcdefABCDEF" for c in value):
        raise ValueError(f"colour {text!r} is not of the form #rrggbb")
    return tuple(int(value[i:i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


class MaterialSpec(StrictModel):
    colours: list[str] = Field(min_length=1, description="base colours (#rrggbb), one drawn per instance")
    second: list[str] = Field(default_factory=list, description="pattern colours; default: the others, hue-shifted")
    textures: list[Texture] = Field(["plain"], min_length=1)
    shine: float = Field(0.3, ge=0, le=1, description="specular strength")
    hue: float = Field(0.02, ge=0, le=0.5, description="random hue jitter, fraction of the colour circle")

    @field_validator("colours", "second")
    @classmethod
    def _valid_colours(cls, values: list[str]) -> list[str]:
        for value in values:
            _hex_colour(value)
        return values


class PartSpec(StrictModel):
    shape: Literal["ellipsoid", "cylinder", "cone", "box"]
    size: Vec3 = Field(description="full extents x, y, z in metres")
    at: Vec3 = Field(description="centre x, y, z in metres (y up, the turntable at y = 0)")
    tilt: Vec3 = Field((0.0, 0.0, 0.0), description="rotation about x, y, z in degrees")
    taper: float = Field(1.0, gt=0, description="cone: top diameter / bottom diameter")
    material: str

    @field_validator("size")
    @classmethod
    def _positive(cls, size: Vec3) -> Vec3:
        if min(size) <= 0:
            raise ValueError("every extent must be positive")
        return size


class CategorySpec(StrictModel):
    parts: list[PartSpec] = Field(min_length=1)
    materials: dict[str, MaterialSpec] = Field(min_length=1)
    scale: tuple[float, float] = Field((0.7, 1.35), description="instance scale range")
    stretch: float = Field(0.2, ge=0, lt=1, description="extra per-axis stretch, +- this fraction")
    free: float = Field(0.0, ge=0, le=1, description="chance that a material ignores its palette and "
                        "textures (man-made things come in any colour)")
    poses: list[Vec3] = Field([(0.0, 0.0, 0.0)], min_length=1,
                              description="resting orientations (x, y, z degrees), one drawn per instance")

    @model_validator(mode="after")
    def _materials_exist(self) -> CategorySpec:
        for part in self.parts:
            if part.material not in self.materials:
                raise ValueError(f"part material {part.material!r} is not one of {sorted(self.materials)}")
        return self


class Catalogue(StrictModel):
    version: Literal[1]
    instances: int = Field(6, ge=1, description="instances per category in the default world")
    categories: dict[str, CategorySpec] = Field(min_length=1)

    @field_validator("categories")
    @classmethod
    def _washington_ids(cls, categories: dict[str, CategorySpec]) -> dict[str, CategorySpec]:
        unknown = sorted(set(categories) - set(WASHINGTON_CATEGORIES))
        if unknown:
            raise ValueError(f"not Washington RGB-D category ids: {', '.join(unknown)}")
        return categories


def load_catalogue(path: str | Path = CATALOGUE_PATH) -> tuple[Catalogue, str]:
    """The validated catalogue and a digest of its text (part of the world's identity)."""
    catalogue = load_yaml_model(path, Catalogue)
    return catalogue, hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


@dataclass(frozen=True)
class Material:
    """A concrete material: base and pattern colours (RGB 0..1), texture, shine, noise fields."""

    colour: np.ndarray
    second: np.ndarray
    texture: str
    frequency: float
    shine: float
    coarse: np.ndarray  # smooth noise, (64, 128) in 0..1
    fine: np.ndarray  # pixel noise, (64, 128) in 0..1


@dataclass(frozen=True)
class InstanceModel:
    """One object instance: its parts (world frame, standing on y = 0) and materials."""

    name: str
    parts: tuple[Part, ...]
    materials: tuple[Material, ...]

    @property
    def height(self) -> float:
        return max(float(p.at[1] + (np.abs(p.rot[1]) * p.size / 2).sum()) for p in self.parts)

    @property
    def radius(self) -> float:
        """Radius of a sphere around (0, height / 2, 0) holding the whole object."""
        centre = np.array([0.0, self.height / 2, 0.0])
        return max(float(np.linalg.norm(p.at - centre) + np.linalg.norm(p.size) / 2) for p in self.parts)


def _jitter_colour(rgb: tuple[float, float, float], hue: float, rng: np.random.Generator) -> np.ndarray:
    h, s, v = colorsys.rgb_to_hsv(*rgb)
    h = (h + rng.normal(0, hue)) % 1.0
    s = float(np.clip(s * rng.uniform(0.8, 1.1), 0, 1))
    v = float(np.clip(v * rng.uniform(0.8, 1.1), 0, 1))
    return np.array(colorsys.hsv_to_rgb(h, s, v))


def _smooth_noise(rng: np.random.Generator, cells: tuple[int, int]) -> np.ndarray:
    import cv2

    small = rng.random(cells).astype(np.float32)
    big = cv2.resize(small, (128, 64), interpolation=cv2.INTER_CUBIC)
    big -= big.min()
    return big / max(float(big.max()), 1e-6)


_ANY_TEXTURES: tuple[str, ...] = ("plain", "blotch", "speckle", "stripes", "vstripes", "band", "checker",
                                   "grid", "dots", "noise")


def _free_colour(rng: np.random.Generator) -> np.ndarray:
    """Any household colour: a uniform hue, mostly saturated, sometimes grey, black or white."""
    if rng.random() < 0.25:
        return np.full(3, rng.choice([0.1, 0.5, 0.92]) * rng.uniform(0.9, 1.05)).clip(0, 1)
    return np.array(colorsys.hsv_to_rgb(rng.random(), rng.uniform(0.4, 0.95), rng.uniform(0.35, 0.95)))


def _sample_material(spec: MaterialSpec, rng: np.random.Generator, free: float) -> Material:
    base_index = int(rng.integers(len(spec.colours)))
    colour = _jitter_colour(_hex_colour(spec.colours[base_index]), spec.hue, rng)
    if spec.second:
        second = _jitter_colour(_hex_colour(spec.second[int(rng.integers(len(spec.second)))]), spec.hue, rng)
    else:
        others = [c for i, c in enumerate(spec.colours) if i != base_index] or spec.colours
        second = _jitter_colour(_hex_colour(others[int(rng.integers(len(others)))]), 0.08, rng)
    texture = spec.textures[int(rng.integers(len(spec.textures)))]
    if rng.random() < free:
        colour, second = _free_colour(rng), _free_colour(rng)
    if rng.random() < free:
        texture = _ANY_TEXTURES[int(rng.integers(len(_ANY_TEXTURES)))]
    return Material(colour, second, texture, float(rng.uniform(3, 9)), spec.shine,
                    _smooth_noise(rng, (int(rng.integers(3, 9)), int(rng.integers(5, 17)))),
                    rng.random((64, 128)).astype(np.float32))


def _rest_on_table(parts: list[Part], pose: np.ndarray) -> tuple[Part, ...]:
    """Turn the whole object by ``pose`` about its centre and set it down on y = 0, centred."""
    from vision.datasets.render import part_corners

    turned = [Part(p.shape, p.size, pose @ p.at, pose @ p.rot, p.material, p.taper) for p in parts]
    corners = np.concatenate([part_corners(p) for p in turned])
    shift = np.array([-(corners[:, 0].max() + corners[:, 0].min()) / 2, -corners[:, 1].min(),
                      -(corners[:, 2].max() + corners[:, 2].min()) / 2])
    return tuple(Part(p.shape, p.size, p.at + shift, p.rot, p.material, p.taper) for p in turned)


def sample_instance(name: str, spec: CategorySpec, rng: np.random.Generator) -> InstanceModel:
    """Draw an instance: scale, per-axis stretch, colours, textures and resting pose."""
    scale = rng.uniform(*spec.scale) * (1 + rng.uniform(-spec.stretch, spec.stretch, size=3))
    names = list(spec.materials)
    materials = tuple(_sample_material(spec.materials[m], rng, spec.free) for m in names)
    parts = [
        Part(p.shape, np.asarray(p.size) * scale, np.asarray(p.at) * scale, rotation(p.tilt),
             names.index(p.material), p.taper)
        for p in spec.parts
    ]
    pose = rotation(tuple(spec.poses[int(rng.integers(len(spec.poses)))]))
    return InstanceModel(name, _rest_on_table(parts, pose), materials)
