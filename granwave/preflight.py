"""Checks of the machine a workflow is about to write to, made before any job starts."""

from __future__ import annotations

import getpass
import os
from pathlib import Path


class PreflightError(RuntimeError):
    """The machine cannot take the workflow's outputs; the message says where and why."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("granwave cannot start:\n  - " + "\n  - ".join(problems))


def _nearest_existing(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def unwritable_folders(folders: list[Path]) -> list[str]:
    """A problem for each folder of ``folders`` that is missing and cannot be created (its
    nearest existing parent is not writable), or exists and is not writable."""
    problems, seen = [], set()
    for folder in folders:
        where = _nearest_existing(Path(folder))
        if where in seen:
            continue
        seen.add(where)
        if where.is_dir() and not os.access(where, os.W_OK | os.X_OK):
            what = ("is not writable" if where == Path(folder)
                    else f"is not writable, so {folder} cannot be created in it")
            problems.append(f"folder {where} {what} (user {getpass.getuser()}): the "
                            f"workflow writes its results there; make it writable (chmod "
                            "u+w) or run the workflow in another folder (snakemake -d DIR)")
    return problems


def check_writable(folders: list[Path]) -> None:
    """Raise :class:`PreflightError` listing :func:`unwritable_folders` of ``folders``."""
    if problems := unwritable_folders(folders):
        raise PreflightError(problems)
