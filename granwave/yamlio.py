"""Read a config's YAML the way YAML 1.2 does, and refuse what would change it silently.

PyPI's PyYAML implements YAML 1.1, where ``N: 0400`` is the octal 256, ``steps: 5:00:00``
the base-60 18000, ``on``/``yes``/``no`` booleans and ``1e-6`` a string; and a key given
twice keeps its last value without a word. :func:`read_config_file` reads with the YAML 1.2
core schema (decimal ``0400`` = 400, no base 60, only true/false as booleans, ``1e-6`` a
number) and raises :class:`YamlError` on a duplicate key, naming the file and both lines;
files that are not UTF-8 text, directories and YAML syntax errors get messages that name
the file too.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml


class YamlError(ValueError):
    """A config file or value that cannot be read as intended; the message says why."""


class DuplicateKey(yaml.YAMLError):
    """A mapping that gives one key twice (raised inside the loader)."""


class DuplicateKeyError(YamlError):
    """A config file or value that gives one key twice; the message names both lines."""


class Yaml12Loader(yaml.SafeLoader):
    """PyYAML's safe loader with the YAML 1.2 core schema's scalars and no duplicate keys."""

    yaml_implicit_resolvers: dict = {}  # replaced below, not inherited from YAML 1.1


_RESOLVERS = (
    ("tag:yaml.org,2002:null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:bool", r"^(?:true|True|TRUE|false|False|FALSE)$", list("tTfF")),
    ("tag:yaml.org,2002:int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$",
     list("-+0123456789")),
    ("tag:yaml.org,2002:float",
     r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
     r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$", list("-+0123456789.")),
)
for _tag, _pattern, _first in _RESOLVERS:
    Yaml12Loader.add_implicit_resolver(_tag, re.compile(_pattern), _first)


def _construct_int(loader: Yaml12Loader, node: yaml.ScalarNode) -> int:
    text = loader.construct_scalar(node)
    if text.startswith("0o"):
        return int(text[2:], 8)
    if text.startswith("0x"):
        return int(text[2:], 16)
    return int(text, 10)  # YAML 1.2: a leading zero is still decimal


def _construct_mapping(loader: Yaml12Loader, node: yaml.MappingNode) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    seen: dict[Any, yaml.Node] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            first = seen.get(key)
        except TypeError:  # an unhashable key (a list or mapping as a key)
            raise yaml.constructor.ConstructorError(
                None, None, f"a key must be text, not {key!r}", key_node.start_mark) from None
        if first is not None:
            raise DuplicateKey(
                f"line {key_node.start_mark.line + 1}: the key {key!r} is given again (first "
                f"at line {first.start_mark.line + 1}); the second value would silently "
                "replace the first: merge them into one")
        seen[key] = key_node
    return loader.construct_mapping(node, deep=True)


Yaml12Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
Yaml12Loader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)


def load_yaml(text: str, name: str = "<text>") -> Any:
    """``text`` read as YAML 1.2 (see the module docstring).

    Raises
    ------
    YamlError
        On a YAML syntax error (:class:`DuplicateKeyError` for a duplicate key), naming
        ``name`` and the line.
    """
    try:
        return yaml.load(text, Loader=Yaml12Loader)  # noqa: S506 (a SafeLoader subclass)
    except DuplicateKey as err:
        raise DuplicateKeyError(f"{name}, {err}") from None
    except yaml.YAMLError as err:
        where = getattr(err, "problem_mark", None)
        line = f", line {where.line + 1}" if where is not None else ""
        what = getattr(err, "problem", None) or str(err)
        raise YamlError(f"{name}{line}: not valid YAML ({what})") from None


def read_config_file(path: str | Path) -> Any:
    """The YAML 1.2 content of the config file ``path``.

    Raises
    ------
    YamlError
        If ``path`` is missing, is a directory, is not UTF-8 text, is not valid YAML or
        repeats a key; the message names the file and what to change.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise YamlError(f"config file {path}: no such file") from None
    except IsADirectoryError:
        raise YamlError(f"config file {path} is a directory: give the path of a YAML file "
                        "(e.g. config/fast.yaml)") from None
    except OSError as err:
        raise YamlError(f"config file {path} cannot be read: {err.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise YamlError(
            f"config file {path} is not UTF-8 text (byte 0x{raw[err.start]:02x} at offset "
            f"{err.start}): a binary file, or text saved in another encoding such as "
            "Latin-1; save it as UTF-8") from None
    return load_yaml(text, str(path))


def duplicate_overrides(entries: list[str]) -> list[str]:
    """Problems with Snakemake ``--config`` entries (``key=value`` texts): a key given
    twice (Snakemake keeps the last), or a mapping value that repeats a key."""
    problems, seen = [], {}
    for entry in entries:
        key, _, value = entry.partition("=")
        if key in seen:
            problems.append(f"--config key '{key}' is given twice ({seen[key]!r} and "
                            f"{entry!r}): the second would silently replace the first; give "
                            "it once")
        seen[key] = entry
        try:
            load_yaml(value, f"--config {key}")
        except DuplicateKeyError as err:
            problems.append(str(err))
        except YamlError:
            pass  # not YAML: Snakemake and the config's checks take it as text
    return problems


def option_values(argv: list[str], *names: str) -> list[str]:
    """The values given to the options ``names`` in a command line: every argument after
    ``--opt`` up to the next option, or the one value of ``--opt=a``."""
    values, taking = [], False
    for arg in argv:
        if arg in names:
            taking = True
        elif arg.startswith("--") and arg.split("=", 1)[0] in names and "=" in arg:
            values.append(arg.split("=", 1)[1])  # argparse: one value in this form
            taking = False
        elif arg.startswith("-"):
            taking = False
        elif taking:
            values.append(arg)
    return values


def config_entries(argv: list[str]) -> list[str]:
    """The ``key=value`` entries of ``--config`` / ``-C`` in a Snakemake command line."""
    return option_values(argv, "--config", "-C")
