"""The config's JSON Schema (schema.yaml beside this file): every key, type and default."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import yaml

SCHEMA_PATH = Path(__file__).with_name("schema.yaml")


@cache
def schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a granwave config."""
    return yaml.safe_load(SCHEMA_PATH.read_text())


def default(*path: str) -> Any:
    """The schema's default of the key at ``path`` (e.g. ``"analysis", "bin_width"``)."""
    node = schema()
    for key in path:
        node = node["properties"][key]
    return node["default"]
