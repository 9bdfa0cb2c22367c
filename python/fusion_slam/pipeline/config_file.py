"""Filter configuration from a YAML file and command-line overrides.

A configuration file holds either :class:`~fusion_slam.SlamConfig` field names or slam_gmapping
ROS parameter names (see :data:`fusion_slam.config.GMAPPING_PARAMETERS`), never both. Which one
is meant is read from a top-level key when there is one, else detected from the names:

- ``fusion_slam:`` → SlamConfig field names below it;
- ``slam_gmapping:`` (or ``gmapping:``, ``/slam_gmapping:``) → slam_gmapping names below it; a
  ROS 2 ``ros__parameters:`` level under either key is looked through;
- no such key: the file's names must all be SlamConfig fields, or all slam_gmapping names
  (names valid in both, like ``particles``, count for either).

slam_gmapping names describe the filter's parameters, not which filter runs: the method is
the file's ``method`` (SlamConfig files only) or the one chosen on the command line (default
``fusion``). Command-line options (``--method``, ``--particles``, ``--seed``, ``--threads``)
override the file.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import yaml

from fusion_slam.config import GMAPPING_NO_EQUIVALENT, GMAPPING_PARAMETERS, SlamConfig
from fusion_slam.pipeline.errors import InputError
from fusion_slam.yaml_numbers import load_yaml

__all__ = [
    "load_config_file",
    "build_config",
    "build_config_with_file",
    "METHODS",
    "METHOD_PRESETS",
    "SLAM_KEYS",
    "GMAPPING_KEYS",
]

METHOD_PRESETS: dict[str, dict[str, Any]] = {
    "rbpf": {"method": "rbpf"},
    "gmapping": {"method": "gmapping"},
    "fusion": {"method": "fusion"},
    "improved": {"method": "fusion", "fused_weight": False, "fused_resampling": False},
}
"""Method names the pipeline accepts → SlamConfig fields. ``improved`` is ``fusion`` with F2 and
F3 off: the improved proposal of Grisetti et al. 2007 (the ablation's fourth row)."""
METHODS = tuple(METHOD_PRESETS)

SLAM_KEYS = ("fusion_slam",)
"""Top-level keys that announce SlamConfig field names."""
GMAPPING_KEYS = ("slam_gmapping", "/slam_gmapping", "gmapping")
"""Top-level keys that announce slam_gmapping parameter names."""

_SLAM_NAMES = frozenset(f.name for f in fields(SlamConfig))
_GMAPPING_NAMES = frozenset(GMAPPING_PARAMETERS) | GMAPPING_NO_EQUIVALENT


def _unwrap_ros2(values: Any, path: Path, key: str) -> Mapping[str, Any]:
    if isinstance(values, Mapping) and set(values) == {"ros__parameters"}:
        values = values["ros__parameters"]
    if not isinstance(values, Mapping):
        raise InputError(f"{path}: '{key}' must hold a mapping of parameter names to values")
    return values


def _read_yaml(path: Path) -> Mapping[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"config file not found: {path}") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read config file {path}: {exc}") from None
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "syntax error"
        raise InputError(f"{path}: not valid YAML ({first})") from None
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: a config file must be a mapping of parameter names to values")
    return data


def load_config_file(path: str | os.PathLike[str]) -> tuple[str, dict[str, Any]]:
    """Read a configuration file (see the module docs).

    Returns:
        ``(style, values)``: ``style`` is ``"slam"`` (SlamConfig names) or ``"gmapping"``
        (slam_gmapping names); ``values`` the names and values as read.

    Raises:
        InputError: missing/unreadable file, bad YAML, unknown or mixed names.
    """
    file = Path(path)
    data = _read_yaml(file)
    slam_keys = [k for k in SLAM_KEYS if k in data]
    gmapping_keys = [k for k in GMAPPING_KEYS if k in data]
    if slam_keys or gmapping_keys:
        if len(data) != 1:
            raise InputError(
                f"{file}: with a top-level '{(slam_keys + gmapping_keys)[0]}' key, the file must "
                f"have no other top-level key (found {sorted(map(str, data))})"
            )
        key = (slam_keys + gmapping_keys)[0]
        style = "slam" if slam_keys else "gmapping"
        values = dict(_unwrap_ros2(data[key], file, key))
    else:
        values = dict(data)
        names = set(map(str, values))
        if names <= _SLAM_NAMES:
            style = "slam"
        elif names <= _GMAPPING_NAMES:
            style = "gmapping"
        else:
            neither = sorted(names - _SLAM_NAMES - _GMAPPING_NAMES)
            if neither:  # a typo, most likely: name it rather than call it a mix
                raise InputError(
                    f"{file}: unknown parameter names (neither SlamConfig fields nor "
                    f"slam_gmapping parameters): {neither}"
                )
            unknown_slam = sorted(names - _SLAM_NAMES)
            unknown_gmapping = sorted(names - _GMAPPING_NAMES)
            hint = (
                "mixes SlamConfig and slam_gmapping names"
                if len(unknown_slam) < len(names) and len(unknown_gmapping) < len(names)
                else "has unknown parameter names"
            )
            raise InputError(
                f"{file}: {hint}: not SlamConfig fields: {unknown_slam}; not slam_gmapping "
                f"parameters: {unknown_gmapping} (put them under a top-level 'fusion_slam:' or "
                "'slam_gmapping:' key to say which)"
            )
    known = _SLAM_NAMES if style == "slam" else _GMAPPING_NAMES
    unknown = sorted(set(map(str, values)) - known)
    if unknown:
        kind = "SlamConfig fields" if style == "slam" else "slam_gmapping parameters"
        raise InputError(f"{file}: not {kind}: {unknown}")
    return style, values


def build_config(
    *,
    config_file: str | os.PathLike[str] | None = None,
    method: str | None = None,
    particles: int | None = None,
    seed: int | None = None,
    threads: int | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> SlamConfig:
    """The filter configuration: defaults, then the file, then the explicit arguments.

    Args:
        config_file: a YAML file (see the module docs), or ``None``.
        method: a name of :data:`METHOD_PRESETS`; ``None`` keeps the file's, else ``"fusion"``.
        particles, seed, threads: override the file's values when not ``None``.
        overrides: further SlamConfig fields, applied last (not ``method``: the method's
            name labels the outputs, so it is chosen by ``method`` or the file).

    Raises:
        InputError: bad file or invalid parameter value, or ``method`` in ``overrides``.
    """
    config, _ = build_config_with_file(
        config_file=config_file,
        method=method,
        particles=particles,
        seed=seed,
        threads=threads,
        overrides=overrides,
    )
    return config


def build_config_with_file(
    *,
    config_file: str | os.PathLike[str] | None = None,
    method: str | None = None,
    particles: int | None = None,
    seed: int | None = None,
    threads: int | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> tuple[SlamConfig, tuple[str, dict[str, Any]] | None]:
    """:func:`build_config`, and the file's ``(style, values)`` as :func:`load_config_file`
    read them (``None`` without a file), for callers that ask what the file itself sets
    without reading it a second time."""
    if overrides and "method" in overrides:
        raise InputError(
            "the method is chosen with --method or the config file, not with --set method=..."
        )
    explicit: dict[str, Any] = {}
    if method is not None:
        if method not in METHOD_PRESETS:
            raise InputError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
        explicit.update(METHOD_PRESETS[method])
    for name, value in (
        ("particles", particles),
        ("seed", seed),
        ("threads", threads),
    ):
        if value is not None:
            explicit[name] = value
    explicit.update(overrides or {})
    contents = None
    try:
        if config_file is not None:
            contents = load_config_file(config_file)
        if contents is None:
            return SlamConfig.from_dict(explicit), None
        style, values = contents
        if style == "slam":
            return SlamConfig.from_dict({**values, **explicit}), contents
        explicit.setdefault("method", "fusion")
        return SlamConfig.from_gmapping(values, **explicit), contents
    except InputError:
        raise
    except (ValueError, TypeError) as exc:
        where = f"{config_file}: " if config_file is not None else ""
        raise InputError(f"{where}{exc}") from None
