"""Texture names and sets, resolved into textures: the procedural families, mosaics,
cluttered scenes, randomised grounds (``deckland.sim.grounds``) and photograph folders.

Names: ``"<family>-<index>"`` (``"grass-12"``), ``"mosaic-<k>"``, ``"cluttered-<scene>"``,
``"wide-<k>"``, ``"wide-sea-<k>"``, or ``"folder:<path>:<i>"`` for the i-th photograph of a
folder; sets: :data:`TEXTURE_SETS`, a folder's path, or a list of any of them.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

from deckland.sim.grounds import ground_set_names, parse_ground_name, wide_ground
from deckland.sim.textures import (
    CLUTTERED_SCENES,
    FAMILIES,
    LAND_FAMILIES,
    TEST_INDICES,
    TRAIN_INDICES,
    WATER_VALIDATION_INDICES,
    Texture,
    cluttered,
    load_texture_folder,
    mosaic,
    procedural,
)

TEXTURE_SETS = (
    "single",
    "train",
    "test",
    "water-train",
    "water-test",
    "water-validation",
    "mosaic",
    "cluttered",
    "wide-train",
    "wide-validation",
    "wide-unseen",
    "wide-sea-train",
    "wide-sea-validation",
)
"""Named sets; ``wide<W>-train`` is ``wide-train`` at W % of its width
(``deckland.sim.grounds``)."""


def texture_names(spec) -> list[str]:
    """Resolve an env's ``textures`` argument into texture names (folders into paths)."""
    if isinstance(spec, (list, tuple)):
        if not spec:
            raise ValueError("textures list is empty; give at least one texture name")
        # Each entry may be a name, a set or a folder: photographs beside procedural ground.
        return [name for entry in spec for name in texture_names(str(entry))]
    if isinstance(spec, str) and not spec.strip():
        # Path("") is the working folder: an empty name must not read every image under it.
        raise ValueError("textures is empty; give a texture set, names or a folder")
    if spec == "single":
        return ["asphalt-1"]
    if spec == "train":
        return [f"{f}-{i}" for f in LAND_FAMILIES for i in TRAIN_INDICES]
    if spec == "test":
        return [f"{f}-{i}" for f in LAND_FAMILIES for i in TEST_INDICES]
    if spec == "water-train":
        return [f"water-{i}" for i in TRAIN_INDICES]
    if spec == "water-test":
        return [f"water-{i}" for i in TEST_INDICES]
    if spec == "water-validation":
        return [f"water-{i}" for i in WATER_VALIDATION_INDICES]
    if spec == "mosaic":
        return ["mosaic-1", "mosaic-2", "mosaic-3"]
    if spec == "cluttered":
        return [f"cluttered-{s}" for s in CLUTTERED_SCENES]
    if isinstance(spec, str) and spec.startswith("wide"):
        names = ground_set_names(spec)
        if names is not None:
            return names
    if isinstance(spec, (str, os.PathLike)) and Path(spec).is_dir():
        return [f"folder:{Path(spec)}:{i}" for i in range(len(load_texture_folder(spec)))]
    if isinstance(spec, str) and ("/" in spec or os.sep in spec):
        raise ValueError(f"texture folder {spec!r} does not exist")
    if isinstance(spec, str):
        parse_texture_name(spec)
        return [spec]
    raise ValueError(
        f"textures={spec!r} is not understood; use one of {', '.join(TEXTURE_SETS)},"
        " a folder path, or a list of names like 'grass-3'"
    )


def parse_texture_name(name: str):
    """Check a single texture name and split it into (kind, argument)."""
    if name.startswith("folder:"):
        folder, _, idx = name[len("folder:") :].rpartition(":")
        if not folder or not idx.isdigit():
            raise ValueError(f"texture {name!r} is not of the form folder:<path>:<index>")
        return "folder", (folder, int(idx))
    if name.startswith("wide"):
        if parse_ground_name(name) is not None:
            return "wide", name
    family, _, rest = name.rpartition("-")
    if family == "mosaic" and rest.isdigit():
        return "mosaic", int(rest)
    if name.startswith("cluttered-"):
        scene = name[len("cluttered-") :]
        if scene not in CLUTTERED_SCENES:
            raise ValueError(
                f"unknown cluttered scene {scene!r}; valid: {', '.join(CLUTTERED_SCENES)}"
            )
        return "cluttered", scene
    if family in FAMILIES and rest.isdigit() and int(rest) >= 1:
        return "procedural", (family, int(rest))
    raise ValueError(
        f"unknown texture {name!r}; valid names are <family>-<index> with family one of"
        f" {', '.join(FAMILIES)}, mosaic-<k>, cluttered-<{'|'.join(CLUTTERED_SCENES)}>,"
        " wide-<k>, wide-sea-<k>,"
        f" or a texture set: {', '.join(TEXTURE_SETS)}"
    )


def get_texture(name: str) -> Texture:
    """The texture a name stands for (``grass-3``, ``mosaic-1``, a photograph of a folder)."""
    kind, arg = parse_texture_name(name)
    if kind == "procedural":
        return procedural(*arg)
    if kind == "mosaic":
        return mosaic(arg)
    if kind == "cluttered":
        return cluttered(arg)
    if kind == "wide":
        return wide_ground(arg)
    folder, idx = arg
    return _folder_textures(folder)[idx]


@lru_cache(maxsize=16)
def _folder_textures(folder: str) -> tuple[Texture, ...]:
    return tuple(load_texture_folder(folder))
