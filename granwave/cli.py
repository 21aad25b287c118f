"""``granwave``: Snakemake with the command line checked first.

Snakemake reads ``--configfile`` and ``--config`` itself before the workflow starts, so a
config file that is a directory or not UTF-8 text, a ``--config foo`` without ``=`` or a
dotted key such as ``systems.main.N=50`` end in Snakemake's own traceback, and a key given
twice keeps its last value silently. ``granwave`` takes exactly Snakemake's options; it
says in one line per problem what is wrong and how to write it, then runs Snakemake with
the same arguments (the workflow validates the config itself, as under plain snakemake).
"""

from __future__ import annotations

import sys

from granwave.yamlio import (
    YamlError,
    config_entries,
    duplicate_overrides,
    option_values,
    read_config_file,
)

#: A key Snakemake's --config accepts (its own rule).
_KEY_RULE = "a letter or _, then letters, digits, _ or -"


def _nested(key: str, value: str) -> str:
    """``a.b.c=v`` written as Snakemake's nested override ``'a={b: {c: v}}'``."""
    first, *rest = key.split(".")
    inner = value
    for part in reversed(rest):
        inner = f"{{{part}: {inner}}}"
    return f"'{first}={inner}'"


def argv_problems(argv: list[str]) -> list[str]:
    """Problems Snakemake would only report as a traceback, or not at all."""
    problems = []
    for path in option_values(argv, "--configfile", "--configfiles"):
        try:
            read_config_file(path)
        except YamlError as err:
            problems.append(str(err))
    entries = config_entries(argv)
    for entry in entries:
        key, eq, value = entry.partition("=")
        if not eq:
            problems.append(f"--config entry {entry!r} has no '=': write key=value, e.g. "
                            "--config accuracy=0.02 'seeds=[1, 2]'")
        elif "." in key:
            problems.append(f"--config entry {entry!r}: Snakemake takes no dotted keys; write "
                            f"the nested override as a mapping, {_nested(key, value)} (nested "
                            "mappings merge key by key into the config)")
        elif not key or not (key[0].isalpha() or key[0] == "_"):
            problems.append(f"--config entry {entry!r}: a key is {_KEY_RULE}")
    return problems + duplicate_overrides([e for e in entries if "=" in e])


def main(argv: list[str] | None = None) -> int:
    """Check ``argv`` (Snakemake's arguments), then run Snakemake with it."""
    argv = sys.argv[1:] if argv is None else argv
    problems = argv_problems(argv)
    if problems:
        print("granwave: invalid command line:\n  - " + "\n  - ".join(problems),
              file=sys.stderr)
        return 2
    from snakemake.cli import main as snakemake_main

    return snakemake_main(argv) or 0


if __name__ == "__main__":
    sys.exit(main())
