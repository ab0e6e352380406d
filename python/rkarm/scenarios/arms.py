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
    joint_names : callable or None
        The names of the (form-checked) table's joints, for values given by joint name
        (:func:`resolve_joint_names`); None for a kind whose joints have no names.
    """

    keys: dict[str, Any]
    joints: Callable[[dict[str, Any]], int]
    per_joint: tuple[str, ...]
    check: Callable[[str, str, dict[str, Any], Rules], None]
    build: Callable[[dict[str, Any]], ArmModel]
    paths: tuple[str, ...] = ()
    joint_names: Callable[[dict[str, Any]], list[str]] | None = None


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
    locked = tuple(arm.get("locked_joints", ()))
    damping = bool(arm.get("damping", False))
    try:  # the file's state is part of the key: an edited file is read again
        stat = os.stat(arm["urdf"])
        version = (stat.st_mtime_ns, stat.st_size)
    except (OSError, ValueError):
        version = (0, 0)  # the loader reports what is wrong with the path
    return _read_tree(arm["urdf"], version, arm.get("base_link"), tips, gravity, locked, damping)


@functools.lru_cache(maxsize=32)
def _read_tree(
    path: str,
    version: tuple[int, int],
    base_link: str | None,
    tips: tuple[str, ...] | None,
    gravity: tuple[float, ...],
    locked: tuple[str, ...],
    damping: bool,
) -> RigidBodyTree:
    """Read once per file state (``version``: mtime and size) and options: a scenario's checks, its
    joint count and its model share one read."""
    return RigidBodyTree.from_urdf(
        path,
        base_link=base_link,
        tip_links=None if tips is None else list(tips),
        gravity=gravity,
        locked_joints=locked,
        damping=damping,
    )


def _check_urdf(where: str, table: str, arm: dict[str, Any], rules: Rules) -> None:
    """The file reads as a tree (the loader's message, with the key), gravity has three entries."""
    if "gravity" in arm and (len(arm["gravity"]) != 3 or not all(math.isfinite(g) for g in arm["gravity"])):
        raise rules.fail(
            where, f"{table}.gravity", f"must be 3 finite numbers (x, y, z in m/s^2), got {arm['gravity']!r}"
        )
    for key, what in (("tip_links", "link"), ("locked_joints", "joint")):
        if key in arm and not all(isinstance(t, str) for t in arm[key]):
            raise rules.fail(where, f"{table}.{key}", f"must be a list of {what} names, got {arm[key]!r}")
    try:
        _tree(arm)
    except (ModelFileError, InvalidArgumentError) as exc:
        raise rules.fail(where, f"{table}.urdf", str(exc)) from None


#: A 3-D arm from a URDF file (rkarm.models.RigidBodyTree): urdf (relative to the scenario file),
#: base_link, tip_links, locked_joints, damping (apply the declared joint damping), gravity (default along -z).
URDF = ArmKind(
    keys={
        "urdf": ("str", True),
        "base_link": ("str", False),
        "tip_links": ("list", False),
        "locked_joints": ("list", False),
        "damping": ("bool", False),
        "gravity": ("vector", False),
    },
    joints=lambda arm: _tree(arm).n,
    per_joint=(),
    check=_check_urdf,
    build=_tree,
    paths=("urdf",),
    joint_names=lambda arm: _tree(arm).joint_names,
)

#: Every kind of arm a scenario may describe, by the name its table's ``kind`` gives.
ARM_KINDS: dict[str, ArmKind] = {"planar": PLANAR, "urdf": URDF}


def resolve_paths(data: dict[str, Any], base: Path) -> None:
    """Make the file names of the scenario's arm tables and of a compiled law's, external torque's or
    system's functions absolute, relative to ``base`` (the scenario file's folder), in place."""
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
    for table, key in (
        (data.get("controller"), "function"),
        (data.get("external_torque"), "function"),
        (data.get("system"), "function"),
        (data.get("system"), "jac"),
    ):
        function = table.get(key) if isinstance(table, dict) else None
        if isinstance(table, dict) and isinstance(function, str) and ".py:" in function:
            # a compiled law's, external torque's or system's file, like an arm's, is relative to the scenario file
            file, _, name = function.rpartition(":")
            try:
                table[key] = f"{(base / file).resolve()}:{name}"
            except (OSError, ValueError):
                pass


#: The per-joint state values that may be given by joint name, in the order they are resolved
#: (a target's unnamed joints keep their initial angle, so the initial angles come first).
BY_NAME: tuple[tuple[str, str], ...] = (
    ("initial", "theta"),
    ("initial", "dtheta"),
    ("initial", "integral"),
    ("target", "theta"),
)


def resolve_joint_names(where: str, data: dict[str, Any], fail: Callable[[str, str, str], Exception]) -> None:
    """Turn the per-joint values given as tables of joint names (``[target.theta]`` with
    ``shoulder = 0.5``) into lists in the arm's joint order, in place. Joints a table does not
    name start at 0 (``initial``) or keep their initial angle (``target.theta``). Only an arm
    whose kind names its joints (``kind = "urdf"``) takes them; an unknown name is an error that
    lists the arm's joints. ``fail(where, key, text)`` makes the error."""
    found = [(t, k) for t, k in BY_NAME if isinstance(data.get(t), dict) and isinstance(data[t].get(k), dict)]
    if not found:
        return
    arm = data.get("arm")
    kind = arm_kind(arm) if isinstance(arm, dict) else None
    first = ".".join(found[0])
    if kind is None or kind.joint_names is None:
        raise fail(
            where,
            first,
            'is a table of joint names; only an arm whose joints have names (kind = "urdf") takes one: '
            "give a list with one number per joint",
        )
    try:
        names = kind.joint_names(arm)  # type: ignore[arg-type]
    except (ModelFileError, InvalidArgumentError, KeyError, TypeError) as exc:
        key = f"arm.{kind.paths[0]}" if kind.paths else "arm"
        raise fail(where, key, f"cannot be read to know the joints' names ({exc})") from None
    for table, key in found:
        given = data[table][key]
        unknown = [name for name in given if name not in names]
        if unknown:
            raise fail(
                where, f"{table}.{key}", f"names no joint {unknown[0]!r}; the arm's joints are {', '.join(names)}"
            )
        for name, value in given.items():
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise fail(where, f"{table}.{key}.{name}", f"must be a number, got {value!r}")
        start = data["initial"].get("theta") if table == "target" and isinstance(data.get("initial"), dict) else None
        default = start if isinstance(start, list) and len(start) == len(names) else [0.0] * len(names)
        data[table] = {**data[table], key: [given.get(name, default[i]) for i, name in enumerate(names)]}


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
