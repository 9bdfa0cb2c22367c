"""YAML reading with YAML 1.2 numbers.

PyYAML follows YAML 1.1, where a float needs a dot: ``1e-3`` and ``5e2`` load as strings, so
``--set linear_update=1e-1`` or ``resolution: 5e-2`` in a config or map file would be refused
as "not a number". ROS 2's parameter files and most YAML writers follow YAML 1.2, where both
are floats. :func:`load_yaml` is ``yaml.safe_load`` with that difference, and one more: a
key given twice in one mapping is an error (PyYAML keeps the last one silently, so a config
file's second ``particles:`` would quietly override the first).
"""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = ["load_yaml"]


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads exponent-form floats without a dot (YAML 1.2) and refuses
    a key given twice in one mapping."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            first_line: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # `<<:` merges; keys may override
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    line = first_line.get(key)
                except TypeError:  # an unhashable key: SafeLoader reports it
                    break
                if line is not None:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"duplicate key {key!r} (line {key_node.start_mark.line + 1}; first "
                        f"given on line {line + 1})",
                        key_node.start_mark,
                    )
                first_line[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)  # type: ignore[arg-type,no-any-return]


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_yaml(text: str) -> Any:
    """Parses YAML text like ``yaml.safe_load``, with ``1e-3`` read as a float."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
