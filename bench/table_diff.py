"""Two tables of the same runs compared value by value: which columns differ, in how many
rows, and by how much (absolute, relative and in units in the last place).

Byte comparison says only *whether* two tables differ; this says where and by how much,
which separates a rounding difference in the last bits (another CPU's SIMD kernels,
another numpy) from a changed result. The rows are matched by ``--key`` columns (default:
by position); both tables must hold the same rows and columns, or it says which do not::

    .venv/bin/python bench/table_diff.py A.csv B.csv --key Gamma,seed,part \
        --name multistability_rerun --title "stored against a fresh clone"

Writes <out>/<name>.{csv,json,md}: one row per column (values compared, values that
differ, the largest absolute and relative difference and ulps). Exits 0 when every value
is identical, 1 otherwise. ``--smoke`` compares two planted tables (seconds).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import bench_parser, output_dir, write_results  # noqa: E402

_COLUMNS = ["column", "values", "differ", "max_abs", "max_rel", "max_ulps"]


def _aligned(a: pd.DataFrame, b: pd.DataFrame, key: Sequence[str]
             ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``a`` and ``b`` with the same rows in the same order (by ``key``, or by position)."""
    if list(a.columns) != list(b.columns):
        only = sorted(set(a.columns) ^ set(b.columns))
        raise ValueError(f"the tables' columns differ: {only or 'the same set, reordered'}")
    if not key:
        if len(a) != len(b):
            raise ValueError(f"the tables hold {len(a)} and {len(b)} rows")
        return a.reset_index(drop=True), b.reset_index(drop=True)
    ia, ib = a.set_index(list(key)), b.set_index(list(key))
    for name, t in (("first", ia), ("second", ib)):
        if t.index.has_duplicates:
            raise ValueError(f"the key {list(key)} repeats in the {name} table")
    if only := set(ia.index) ^ set(ib.index):
        raise ValueError(f"rows of the key {list(key)} in one table only: "
                         f"{sorted(only, key=str)[:5]}")
    ia = ia.sort_index()
    return ia.reset_index(), ib.loc[ia.index].reset_index()


def _numeric(u: np.ndarray, v: np.ndarray) -> dict[str, float]:
    """Counts and the largest differences of two float columns (NaN equals NaN)."""
    same = (u == v) | (np.isnan(u) & np.isnan(v))
    differ = ~same
    out = {"values": int(u.size), "differ": int(differ.sum()), "max_abs": 0.0,
           "max_rel": 0.0, "max_ulps": 0.0}
    both = differ & np.isfinite(u) & np.isfinite(v)
    if both.any():
        d = np.abs(u[both] - v[both])
        scale = np.maximum(np.abs(u[both]), np.abs(v[both]))
        out.update(max_abs=float(d.max()), max_rel=float((d / scale).max()),
                   max_ulps=float((d / np.spacing(scale)).max()))
    if (differ & ~both).any():  # a NaN or inf against a number
        out.update(max_abs=np.inf, max_rel=np.inf, max_ulps=np.inf)
    return out


def compare(a: pd.DataFrame, b: pd.DataFrame, key: Sequence[str] = ()) -> pd.DataFrame:
    """One row per column of the two tables (rows matched by ``key``): how many values it
    holds, how many differ, and for numbers the largest absolute and relative difference
    and the largest in ulps (units in the last place of the larger value); ∞ where a
    number meets a NaN or infinity."""
    a, b = _aligned(a, b, key)
    rows = []
    for c in a.columns:
        if pd.api.types.is_numeric_dtype(a[c]) and pd.api.types.is_numeric_dtype(b[c]):
            rows.append({"column": c, **_numeric(a[c].to_numpy(float), b[c].to_numpy(float))})
        else:
            sa, sb = a[c].fillna("").astype(str), b[c].fillna("").astype(str)
            rows.append({"column": c, "values": len(sa), "differ": int((sa != sb).sum()),
                         "max_abs": np.nan, "max_rel": np.nan, "max_ulps": np.nan})
    return pd.DataFrame(rows, columns=_COLUMNS)


def summary(table: pd.DataFrame, first: str, second: str, title: str) -> str:
    """The report: the totals and the columns that differ."""
    n, d = int(table["values"].sum()), int(table["differ"].sum())
    lines = [f"# {title}", "", f"First: {first}", f"Second: {second}", "",
             f"{n - d} of {n} values identical, {d} differ, in "
             f"{int((table['differ'] > 0).sum())} of {len(table)} columns."]
    differ = table[table["differ"] > 0]
    if len(differ):
        lines += ["", differ.to_markdown(index=False, floatfmt=".3g")]
    return "\n".join(lines)


def _planted() -> tuple[pd.DataFrame, pd.DataFrame]:
    """Two small tables: one value a ulp apart, one changed by 1e-3, one label changed."""
    a = pd.DataFrame({"Gamma": [2.0, 3.0, 4.0], "seed": [1, 1, 1],
                      "amplitude": [0.1, 0.2, 0.3], "state": ["f/2", "f/2", "f/4"],
                      "line": [7.8069480598844905, 28.635268297530505, 1.0]})
    b = a.iloc[::-1].copy()
    b.loc[b["Gamma"] == 3.0, "line"] = np.nextafter(28.635268297530505, 30.0)
    b.loc[b["Gamma"] == 4.0, "amplitude"] = 0.3003
    b.loc[b["Gamma"] == 2.0, "state"] = "none"
    return a, b


def main(argv: Sequence[str] | None = None) -> int:
    parser = bench_parser(__doc__)
    parser.add_argument("first", nargs="?", type=Path)
    parser.add_argument("second", nargs="?", type=Path)
    parser.add_argument("--key", default="", help="comma-separated columns that match rows")
    parser.add_argument("--name", default="table_diff")
    parser.add_argument("--title", default="Two tables compared value by value")
    args = parser.parse_args(argv)
    if args.smoke:
        a, b = _planted()
        first, second, key = "planted", "planted, three values changed", ("Gamma", "seed")
    else:
        if args.first is None or args.second is None:
            parser.error("give two tables (or --smoke)")
        # copy(): one block per dtype (pandas 3 reads one per column, and re-indexing
        # such a wide table warns of fragmentation)
        a, b = pd.read_csv(args.first).copy(), pd.read_csv(args.second).copy()
        first, second = str(args.first), str(args.second)
        key = tuple(k for k in args.key.split(",") if k)
    table = compare(a, b, key)
    text = summary(table, first, second, args.title)
    write_results(args.name, table, text, {"first": first, "second": second,
                                           "key": list(key)}, out=output_dir(args))
    print(text)
    return 0 if table["differ"].sum() == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
