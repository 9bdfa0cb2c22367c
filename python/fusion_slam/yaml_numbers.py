"""YAML reading with YAML 1.2 numbers.

PyYAML follows YAML 1.1, where a float needs a dot: ``1e-3`` and ``5e2`` load as strings, so
``--set linear_update=1e-1`` or ``resolution: 5e-2`` in a config or map file would be refused
as "not a number". ROS 2's parameter files and most YAML writers follow YAML 1.2, where both
are floats. :func:`load_yaml` is ``yaml.safe_load`` with that one difference.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = ["load_yaml"]


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads exponent-form floats without a dot (YAML 1.2)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml(text: str) -> Any:
    """Parses YAML text like ``yaml.safe_load``, with ``1e-3`` read as a float."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
