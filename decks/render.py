"""Render the Jinja2 decks in ``templates/``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jinja2

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


def render(name: str, context: dict[str, Any], folder: Path = TEMPLATES) -> str:
    """Render template ``name`` (e.g. ``"vibrate.lmp.j2"``) of ``folder`` (the repository's
    templates/, or another revision's for a benchmark); a missing variable is an error."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(folder),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=False,
    )
    return env.get_template(name).render(**context)
