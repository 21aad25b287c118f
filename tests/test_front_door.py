"""The README's install lines: CI runs exactly its test line, and the environment they
build is the one constraints.txt pins (the numerical libraries set the tables' last bits:
bench/results/multistability_simd.md shows how far a change of kernels moves them)."""

from __future__ import annotations

import re
from importlib.metadata import version

from tests.conftest import ROOT

#: The distributions whose versions decide the numbers (or the engine) a run produces.
NUMERICAL = ("numpy", "scipy", "pandas", "matplotlib", "lammps", "mpich", "snakemake",
             "MDAnalysis")


def _fenced_commands(text: str) -> list[str]:
    """The single-line commands of the markdown's ```bash blocks."""
    return [line.strip() for block in re.findall(r"```bash\n(.*?)```", text, re.S)
            for line in block.splitlines() if line.strip()]


def _constraints() -> dict[str, str]:
    lines = (ROOT / "constraints.txt").read_text().splitlines()
    pins = [line.split("==") for line in lines if line and not line.startswith("#")]
    assert all(len(p) == 2 for p in pins), "every line of constraints.txt is name==version"
    return {name.lower(): ver for name, ver in pins}


def test_ci_runs_exactly_the_readme_test_line():
    tests = [c for c in _fenced_commands((ROOT / "README.md").read_text()) if "pytest" in c]
    assert len(tests) == 1, tests
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert tests[0] in ci


def test_both_install_lines_use_the_constraints():
    installs = [c for c in _fenced_commands((ROOT / "README.md").read_text())
                if "pip install" in c]
    assert len(installs) == 2
    assert all('pip install -q -c constraints.txt -e ".[test]"' in c for c in installs)


def test_the_environment_is_the_pinned_one():
    """A suite run in an environment the README's line did not build (another numpy, say)
    says so here rather than in a last-bit difference of some table."""
    pins = _constraints()
    for name in NUMERICAL:
        assert name.lower() in pins, f"{name} is not pinned in constraints.txt"
        assert version(name) == pins[name.lower()], (
            f"{name} {version(name)} is installed, constraints.txt pins {pins[name.lower()]}:"
            " rebuild the venv with the README's line (or regenerate constraints.txt)")
