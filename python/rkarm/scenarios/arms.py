"""How a scenario file's arm tables (``[arm]``, ``[controller.model]``) become arm models: one
:class:`ArmKind` per kind of arm, chosen by the table's ``kind`` key (default ``"planar"``).

A kind is its table's keys (declared for :mod:`rkarm._schema`), the checks of their values, the
number of joints it describes, and the :class:`rkarm.models.ArmModel` it builds. The scenario
schema, :class:`rkarm.scenarios.Scenario` and the runs read arms only through :data:`ARM_KINDS`,
so a new kind of arm (a robot description file, say) is one entry here.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._schema import Schema
from ..errors import InvalidArgumentError, ModelFileError
from ..models import ArmModel, PlanarChain, RigidBodyTree


@dataclass(frozen=True)
class ArmKind:
    """One kind of arm a scenario table may describe.

    Attributes
    ----------
    keys : dict
        The table's keys (besides ``kind``): key -> (form, required), as :mod:`rkarm._schema` reads them.
    joints : callable
        The number of joints the (form-checked) table describes.
    per_joint : tuple of str
        The keys that hold one entry per joint (their lengths are checked against ``joints``).
    check : callable
        ``check(where, table_name, table, rules)``: the values' checks, with the scenario schema's
        :class:`Rules` (so that every kind words its errors as the schema does).
    build : callable
        The arm model of a checked table.
    paths : tuple of str
        The keys that name files, relative to the scenario file (made absolute when it is loaded).
    """

    keys: dict[str, Any]
    joints: Callable[[dict[str, Any]], int]
    per_joint: tuple[str, ...]
    check: Callable[[str, str, dict[str, Any], Rules], None]
    build: Callable[[dict[str, Any]], ArmModel]
    paths: tuple[str, ...] = ()


@dataclass(frozen=True)
class Rules:
    """The scenario schema's value checks, handed to a kind's ``check``."""

    #: ``entries(where, key, value, ok, what)``: each entry of a number or list must pass ``ok``.
    entries: Callable[[str, str, Any, Callable[[Any], bool], str], None]
    #: ``fail(where, key, text)``: the error for one key.
    fail: Callable[[str, str, str], Exception]


def _check_planar(where: str, table: str, arm: dict[str, Any], rules: Rules) -> None:
    """Masses and lengths finite and > 0 (a massless or zero-length link makes M singular), g finite."""
    for key in ("masses", "lengths"):
        rules.entries(where, f"{table}.{key}", arm[key], lambda x: math.isfinite(x) and x > 0, "finite and > 0")
    if not arm["masses"]:
        raise rules.fail(where, f"{table}.masses", "must have at least one entry (one per link)")
    if "gravity" in arm and not math.isfinite(arm["gravity"]):
        raise rules.fail(where, f"{table}.gravity", f"must be a finite number (m/s^2), got {arm['gravity']!r}")


#: The planar chain of point masses (rkarm.models.PlanarChain): masses, lengths, gravity.
PLANAR = ArmKind(
    keys={"masses": ("vector", True), "lengths": ("vector", True), "gravity": ("number", False)},
    joints=lambda arm: len(arm["masses"]),
    per_joint=("masses", "lengths"),
    check=_check_planar,
    build=lambda arm: PlanarChain(arm["masses"], arm["lengths"], arm.get("gravity", 9.81)),
)


def _tree(arm: dict[str, Any]) -> RigidBodyTree:
    """The tree of a (form-checked) urdf table; read once per file and options."""
    gravity = tuple(arm.get("gravity", (0.0, 0.0, -9.81)))
    tips = tuple(arm["tip_links"]) if "tip_links" in arm else None
    try:  # the file's state is part of the key: an edited file is read again
        stat = os.stat(arm["urdf"])
        version = (stat.st_mtime_ns, stat.st_size)
    except (OSError, ValueError):
        version = (0, 0)  # the loader reports what is wrong with the path
    return _read_tree(arm["urdf"], version, arm.get("base_link"), tips, gravity)


@functools.lru_cache(maxsize=32)
def _read_tree(
    path: str, version: tuple[int, int], base_link: str | None, tips: tuple[str, ...] | None, gravity: tuple[float, ...]
) -> RigidBodyTree:
    """Read once per file state (``version``: mtime and size) and options: a scenario's checks, its
    joint count and its model share one read."""
    return RigidBodyTree.from_urdf(
        path, base_link=base_link, tip_links=None if tips is None else list(tips), gravity=gravity
    )


def _check_urdf(where: str, table: str, arm: dict[str, Any], rules: Rules) -> None:
    """The file reads as a tree (the loader's message, with the key), gravity has three entries."""
    if "gravity" in arm and (len(arm["gravity"]) != 3 or not all(math.isfinite(g) for g in arm["gravity"])):
        raise rules.fail(
            where, f"{table}.gravity", f"must be 3 finite numbers (x, y, z in m/s^2), got {arm['gravity']!r}"
        )
    if "tip_links" in arm and not all(isinstance(t, str) for t in arm["tip_links"]):
        raise rules.fail(where, f"{table}.tip_links", f"must be a list of link names, got {arm['tip_links']!r}")
    try:
        _tree(arm)
    except (ModelFileError, InvalidArgumentError) as exc:
        raise rules.fail(where, f"{table}.urdf", str(exc)) from None


#: A 3-D arm from a URDF file (rkarm.models.RigidBodyTree): urdf (relative to the scenario file),
#: base_link, tip_links, gravity (default along -z).
URDF = ArmKind(
    keys={
        "urdf": ("str", True),
        "base_link": ("str", False),
        "tip_links": ("list", False),
        "gravity": ("vector", False),
    },
    joints=lambda arm: _tree(arm).n,
    per_joint=(),
    check=_check_urdf,
    build=_tree,
    paths=("urdf",),
)

#: Every kind of arm a scenario may describe, by the name its table's ``kind`` gives.
ARM_KINDS: dict[str, ArmKind] = {"planar": PLANAR, "urdf": URDF}


def resolve_paths(data: dict[str, Any], base: Path) -> None:
    """Make the file names of the scenario's arm tables absolute, relative to ``base`` (the
    scenario file's folder), in place."""
    tables = [
        data.get("arm"),
        (data.get("controller") or {}).get("model") if isinstance(data.get("controller"), dict) else None,
    ]
    for table in tables:
        if not isinstance(table, dict) or (kind := arm_kind(table)) is None:
            continue
        for key in kind.paths:
            if isinstance(table.get(key), str):
                try:
                    table[key] = str((base / table[key]).resolve())
                except (OSError, ValueError):  # a name no file can have: the loader reports it
                    continue


def arm_kind(table: dict[str, Any]) -> ArmKind | None:
    """The kind of an arm table (None for an unknown ``kind``)."""
    kind = table.get("kind", "planar")
    return ARM_KINDS.get(kind) if isinstance(kind, str) else None


def arm_schema(table: dict[str, Any]) -> Schema:
    """The schema of one arm table: its kind's keys and ``kind`` (the planar chain's keys for an unknown
    kind, whose ``kind`` value the caller refuses)."""
    kind = arm_kind(table) or PLANAR
    return {"": {**kind.keys, "kind": ("str", False)}}


def build_arm(table: dict[str, Any]) -> ArmModel:
    """The arm model of a checked arm table."""
    kind = arm_kind(table)
    assert kind is not None, "the scenario was checked"
    return kind.build(table)
