"""Load and validate a granwave configuration.

``load_config`` is called by the Snakefile before any job is scheduled: a bad key or value
raises :class:`ConfigError` naming every offending key and value, and what would be
valid, so nothing starts and nothing already computed is touched. The schema
(``schema.yaml``, :mod:`granwave.schema`) owns every default; the checks that need several
values at once are in :mod:`granwave.checks`; what a config implies for the scene is in
:mod:`granwave.scene`, the sweep plan in :mod:`granwave.plan`. ``layered_config`` builds
the raw config of a Snakemake call (config file plus ``--config`` overrides).
"""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path
from typing import Any

import jsonschema

from granwave import checks
from granwave.figure_choices import resolve_figures
from granwave.scene import FRONT_PATH, shortest_contact, timestep_for_accuracy
from granwave.schema import schema
from granwave.yamlio import DuplicateKeyError, YamlError, load_yaml, read_config_file


class ConfigError(ValueError):
    """Invalid configuration; the message lists each offending key and value."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("invalid granwave config:\n  - " + "\n  - ".join(problems))

    def __reduce__(self):  # raised in a worker process: keep the list of problems
        return (ConfigError, (self.problems,))


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "<top level>"


#: What the top level of a config must name, with an example.
NO_SYSTEMS = ("config key 'systems' is missing: a config names at least one system, e.g. "
              "systems: {main: {W: 16.0, N: 800, Gamma: [2.0, 3.0], f: [10.0]}}")


def _describe(error: jsonschema.ValidationError, texts: dict[tuple, str] | None = None) -> str:
    """One line per schema violation: the dotted key, the value, what was expected.

    ``texts``: the original text of values read as numbers (see :func:`_coerce_numbers`).
    """
    where = tuple(error.absolute_path)
    if texts and where in texts:
        return (f"config key '{_key(where)}' = {texts[where]!r} (read as the number "
                f"{error.instance!r}): {error.message}")
    if error.validator == "required" and not where and "'systems'" in error.message:
        return NO_SYSTEMS
    if "propertyNames" in error.schema_path:
        name = str(error.instance)
        shown = name if len(name) <= 40 else f"{name[:37]}... ({len(name)} characters)"
        return (f"system name {shown!r} under '{_key(where)}' cannot name a folder "
                "(results/<name>/): it must start with a letter, hold only letters, digits, "
                "_ and -, and be at most 64 characters long")
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(error.instance) - set(allowed))
        where = _key(error.absolute_path)
        keys = ", ".join(f"'{_key([*error.absolute_path, k])}'" for k in extra)
        hint = f" (known keys here: {', '.join(allowed)})" if allowed else ""
        return f"unknown config key {keys} under {where}{hint}"
    if error.validator == "required":
        return f"config key '{_key(error.absolute_path)}': {error.message}"
    if error.validator == "uniqueItems":
        return (
            f"config key '{_key(error.absolute_path)}' = {error.instance!r} "
            "has duplicate entries"
        )
    hint = ""
    if (error.validator == "type" and isinstance(error.instance, str)
            and _wants(error.schema) & {"number", "integer"}):
        hint = (" (write a plain decimal number: YAML 1.2 reads forms such as 5:00:00 "
                "as text, not as base 60)")
    return (f"config key '{_key(error.absolute_path)}' = {error.instance!r}: "
            f"{error.message}{hint}")


def yaml_value(text: str) -> Any:
    """``text`` typed as a YAML 1.2 value (number, bool, null, list, mapping or string).

    Raises
    ------
    ConfigError
        If ``text`` is a mapping that repeats a key.
    """
    try:
        return load_yaml(text)
    except DuplicateKeyError as err:
        raise ConfigError([str(err)]) from None
    except YamlError:
        return text


def _wants(node_schema: dict[str, Any]) -> set[str]:
    kind = node_schema.get("type", [])
    return {kind} if isinstance(kind, str) else set(kind)


def _coerce_numbers(node: Any, node_schema: dict[str, Any], path: tuple,
                    texts: dict[tuple, str]) -> Any:
    """``node`` with numbers written as text (``"1e-6"``: YAML 1.1 reads ``1e-6`` and
    ``1e6`` as strings) turned into numbers where the schema wants one; an integral value
    (also one written as a float, 1.0e+6) becomes an int where the schema wants an
    integer. ``texts`` records the original text of each converted value (by path) for
    the error messages."""
    wants = _wants(node_schema)
    if (isinstance(node, float) and "integer" in wants and "number" not in wants
            and node.is_integer()):
        return int(node)  # 1.0e+6 where a count is wanted: the decks need an integer
    if isinstance(node, str) and wants & {"number", "integer"}:
        try:
            value = float(node.strip().replace("_", ""))
        except ValueError:
            return node
        texts[path] = node
        if "integer" in wants and value.is_integer():
            return int(value)
        return value
    if isinstance(node, dict):
        props = node_schema.get("properties", {})
        extra = node_schema.get("additionalProperties")
        out = {}
        for key, value in node.items():
            sub = props.get(key, extra if isinstance(extra, dict) else {})
            out[key] = _coerce_numbers(value, sub, (*path, key), texts)
        return out
    if isinstance(node, list) and isinstance(node_schema.get("items"), dict):
        return [_coerce_numbers(v, node_schema["items"], (*path, i), texts)
                for i, v in enumerate(node)]
    return node


def _non_finite(node: Any, path: tuple = ()) -> list[tuple]:
    """Paths of every NaN or infinite number in ``node`` (YAML .nan, .inf)."""
    if isinstance(node, float) and not math.isfinite(node):
        return [path]
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _non_finite(v, (*path, k))]
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _non_finite(v, (*path, i))]
    return []


def _fill_defaults(node: Any, node_schema: dict[str, Any]) -> None:
    """Insert schema defaults into ``node`` in place, depth first."""
    if not isinstance(node, dict):
        return
    for name, sub in node_schema.get("properties", {}).items():
        if name not in node and "default" in sub:
            node[name] = copy.deepcopy(sub["default"])
        if name in node:
            _fill_defaults(node[name], sub)
    extra = node_schema.get("additionalProperties")
    if isinstance(extra, dict):
        for name, value in node.items():
            if name not in node_schema.get("properties", {}):
                _fill_defaults(value, extra)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` laid on ``base``: mappings merge key by key, anything else replaces."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _typed(value: Any) -> Any:
    """A ``--config`` value with its text leaves typed as YAML (Snakemake leaves nested
    values as text: ``vibrate={periods: 5}`` arrives as {'periods': '5'})."""
    if isinstance(value, str):
        return yaml_value(value)
    if isinstance(value, dict):
        return {k: _typed(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_typed(v) for v in value]
    return value


def layered_config(files: list[str | Path], overrides: dict[str, Any] | None) -> dict[str, Any]:
    """The raw config of a Snakemake call: ``files`` (``--configfile``, else config.yaml)
    merged in order, then the ``--config`` overrides on top, their values typed as YAML.

    Raises
    ------
    ConfigError
        If the result names no systems.
    """
    raw: dict[str, Any] = {}
    for path in files:
        try:
            loaded = read_config_file(path) or {}
        except YamlError as err:
            raise ConfigError([str(err)]) from None
        if not isinstance(loaded, dict):
            raise ConfigError([f"{path}: a config is a mapping of keys to values"])
        raw = _merge(raw, loaded)
    raw = _merge(raw, _typed(dict(overrides or {})))
    if "systems" not in raw:
        names = ", ".join(str(p) for p in files) or "no config file"
        raise ConfigError([f"{NO_SYSTEMS} (read: {names}"
                           f"{' and --config ' + ', '.join(overrides) if overrides else ''})"])
    return raw


def _key_problems(node: Any, path: tuple = ()) -> list[str]:
    """Keys that are not text (YAML reads ``true`` as a boolean, ``2024`` as a number):
    a system name or a key must be a string."""
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _key_problems(v, (*path, i))]
    if not isinstance(node, dict):
        return []
    problems = []
    for key, value in node.items():
        if not isinstance(key, str):
            kind = {"bool": "boolean", "int": "number", "float": "number"}.get(
                type(key).__name__, type(key).__name__)
            problems.append(
                f"config key {key!r} under {_key(path)} was read as a {kind}, not as text "
                f"(a system name and every key must be text): quote it, e.g. "
                f"'{str(key).lower() if isinstance(key, bool) else key}':")
        problems += _key_problems(value, (*path, str(key)))
    return problems


def _get(node: Any, path: tuple) -> Any:
    for key in path:
        node = node[key]
    return node


def load_config(source: dict[str, Any] | str | Path) -> dict[str, Any]:
    """Validate a config (a mapping or a YAML path) and return it with defaults filled.

    Raises
    ------
    ConfigError
        Listing every unknown key, wrong type, out-of-range or inconsistent value.
    """
    if isinstance(source, str | Path):
        try:
            raw = read_config_file(source) or {}
        except YamlError as err:
            raise ConfigError([str(err)]) from None
    else:
        raw = copy.deepcopy(dict(source))
    if not isinstance(raw, dict):
        raise ConfigError([f"a config is a mapping of keys to values, not {raw!r}"])
    problems = _key_problems(raw)
    if problems:
        raise ConfigError(problems)
    texts: dict[tuple, str] = {}
    raw = _coerce_numbers(raw, schema(), (), texts)
    bad_numbers = _non_finite(raw)
    problems = [f"config key '{_key(p)}' = {texts.get(p, _get(raw, p))!r} is not a finite "
                "number (.nan, .inf): every number must be finite" for p in bad_numbers]
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(raw), key=lambda e: list(map(str, e.absolute_path)))
    problems += [_describe(e, texts) for e in errors
                 if tuple(e.absolute_path) not in bad_numbers]
    if problems:
        raise ConfigError(problems)
    explicit_dt = "timestep" in raw
    explicit_figures = set(raw.get("figures", {}))
    _fill_defaults(raw, schema())
    resolve_figures(raw, explicit_figures)
    if raw["accuracy"] is not None:
        if explicit_dt:
            raise ConfigError([f"config keys 'timestep' = {raw['timestep']!r} and 'accuracy' = "
                               f"{raw['accuracy']!r}: set one of them, not both"])
        try:
            raw["timestep"], _ = timestep_for_accuracy(raw["accuracy"])
        except ValueError as err:
            raise ConfigError([f"config key 'accuracy' = {raw['accuracy']!r}: {err}"]) from err
    problems = checks.problems(raw)
    if raw["accuracy"] is not None:
        problems = [_via_accuracy(raw, p) if "timestep" in p else p for p in problems]
    if problems:
        raise ConfigError(problems)
    return raw


def _via_accuracy(cfg: dict[str, Any], problem: str, front: Path = FRONT_PATH) -> str:
    """A problem with the timestep that ``accuracy`` chose, said of ``accuracy`` with the
    accuracies whose timestep resolves the shortest contact."""
    with front.open() as fh:
        rows = sorted((float(r["max_rel_err"]), float(r["dt"])) for r in csv.DictReader(fh))
    need = cfg["guards"]["min_steps_per_contact"]
    unusable = [err for err, dt in rows if shortest_contact(cfg) / dt < need]
    valid = ""
    if problem.startswith("config key 'timestep'") and unusable:
        valid = (f"; use accuracy < {min(unusable):.3g} (larger accuracies choose a timestep "
                 "that does not resolve the contacts)")
    return (f"config key 'accuracy' = {cfg['accuracy']!r} chooses the measured timestep "
            f"{cfg['timestep']:g} s (granwave/data/timestep_front.csv), and then: "
            f"{problem}{valid}")
