"""The total-shear LAMMPS plugin (plugins/totalshear), built on demand from the repository.

It adds pair style ``gran/hooke/total`` and fix ``wall/gran/total``: the source's shear
rule, the total shear displacement of a contact kept when it slides (docs/model.md), and
(the wall in its ``rescaled`` mode) LAMMPS's own wall law in a tighter loop. A LAMMPS deck
loads it with ``plugin load`` when ``contact.shear_history`` is ``total`` or
``engine.wall_style`` is ``plugin`` (the default). It is
compiled with cmake and a C++17 compiler against the installed lammps wheel (its headers,
library and MPICH) into an ignored folder, once per version of its sources and of the
wheel: the stamp beside the product names the hash it was built from.
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.metadata
import importlib.util
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

from granwave.schema import default

ROOT = Path(__file__).resolve().parent.parent
#: The plugin's sources: C++ files and their CMakeLists.txt.
SOURCES = ROOT / "plugins" / "totalshear"
#: Where the workflow builds it (ignored by git).
BUILD = ROOT / "build" / "totalshear"
PRODUCT = "totalshearplugin.so"
#: How to get the build tools on Debian/Ubuntu, for the message when one is missing.
INSTALL = "apt-get install -y g++ cmake"


class PluginBuildError(RuntimeError):
    """The plugin cannot be built: a missing tool, or a failed configure or compile."""


def shear_history(params: dict[str, Any]) -> str:
    """The run's ``contact.shear_history``; a run recorded without it used ``rescaled``."""
    return params["contact"].get("shear_history", default("contact", "shear_history"))


def wall_style(params: dict[str, Any]) -> str:
    """The run's ``engine.wall_style``; a run recorded without it uses the default."""
    return params["engine"].get("wall_style", default("engine", "wall_style"))


def deck_plugin(params: dict[str, Any]) -> dict[str, Any]:
    """The deck variables of the contact law: ``shear_history``, ``wall_style`` and
    ``plugin`` (the built plugin's absolute path where a LAMMPS deck uses its wall or the
    ``total`` rule, else None; built here if needed)."""
    rule, walls = shear_history(params), wall_style(params)
    needs = params["engine"]["name"] == "lammps" and (rule == "total" or walls == "plugin")
    return {"shear_history": rule, "wall_style": walls,
            "plugin": str(build_plugin()) if needs else None}


def lammps_cmake_dir() -> Path:
    """The installed lammps wheel's ``cmake/LAMMPS`` folder (its CMake package files)."""
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        raise PluginBuildError("the lammps wheel is not installed (pip install -e .)")
    folder = Path(spec.submodule_search_locations[0]) / "cmake" / "LAMMPS"
    if not (folder / "LAMMPS_Targets.cmake").is_file():
        raise PluginBuildError(f"the lammps wheel has no CMake package files in {folder}")
    return folder


def _mpicxx() -> str | None:
    """The MPICH wheel's compiler wrapper: the plugin must see the same mpi.h as the
    engine (a system Open MPI's would give LAMMPS's classes another layout)."""
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    found = [p.locate() for p in files if p.name == "mpicxx" and "bin" in p.parts]
    return str(found[0].resolve()) if found else None


def build_key() -> str:
    """Hash of the plugin's sources, the lammps wheel's version and its location."""
    digest = hashlib.sha256()
    for path in sorted(p for p in SOURCES.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(SOURCES)).encode() + b"\0" + path.read_bytes())
    digest.update(importlib.metadata.version("lammps").encode())
    digest.update(str(lammps_cmake_dir()).encode())
    return digest.hexdigest()


def _current(product: Path, stamp: Path, key: str) -> bool:
    return product.is_file() and stamp.is_file() and stamp.read_text().strip() == key


def build_tools() -> dict[str, str]:
    """cmake, the C++ compiler (``$CXX``, else g++ or c++) and the MPICH wrapper; raises
    :class:`PluginBuildError` naming every one that is missing."""
    tools = {"cmake": shutil.which("cmake"),
             "C++ compiler": os.environ.get("CXX") or shutil.which("g++") or shutil.which("c++"),
             "mpicxx": _mpicxx()}
    missing = [name for name, path in tools.items() if not path]
    if missing:
        hints = {"cmake": INSTALL, "C++ compiler": INSTALL,
                 "mpicxx": "the mpich wheel: pip install -e . (lammps[mpi])"}
        raise PluginBuildError(
            "building the total-shear LAMMPS plugin (contact.shear_history: total) needs "
            + ", ".join(f"{name} (not found; {hints[name]})" for name in missing))
    return {k: str(v) for k, v in tools.items()}


def _run(cmd: list[str], log: Path) -> None:
    with log.open("a") as out:
        out.write("$ " + " ".join(cmd) + "\n")
        out.flush()
        proc = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT, check=False)
    if proc.returncode != 0:
        tail = "\n".join(log.read_text(errors="replace").splitlines()[-25:])
        raise PluginBuildError(f"building the total-shear LAMMPS plugin failed: {cmd[0]} "
                               f"exited with status {proc.returncode}; the end of {log}:\n{tail}")


def build_plugin(build_dir: Path = BUILD, jobs: int = 2) -> Path:
    """The plugin's shared library in ``build_dir``, compiled first unless the one there was
    built from these sources for this wheel.

    Concurrent callers (parallel relax jobs) wait on a lock in ``build_dir``, and the
    library is replaced atomically, so a running engine keeps the one it loaded.

    Raises
    ------
    PluginBuildError
        A missing cmake, compiler or MPICH wrapper (named, with how to install it), or a
        failed build (with the end of ``build_dir/build.log``).
    """
    product, stamp = build_dir / PRODUCT, build_dir / (PRODUCT + ".key")
    key = build_key()
    if _current(product, stamp, key):
        return product
    build_dir.mkdir(parents=True, exist_ok=True)
    with (build_dir / ".lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if _current(product, stamp, key):  # another job built it meanwhile
            return product
        tools, tree, log = build_tools(), build_dir / "cmake", build_dir / "build.log"
        log.write_text("")
        _run([tools["cmake"], "-S", str(SOURCES), "-B", str(tree), "-DCMAKE_BUILD_TYPE=Release",
              f"-DCMAKE_CXX_COMPILER={tools['C++ compiler']}",
              f"-DMPI_CXX_COMPILER={tools['mpicxx']}",
              f"-DLAMMPS_DIR={lammps_cmake_dir()}"], log)
        _run([tools["cmake"], "--build", str(tree), "-j", str(jobs)], log)
        tmp = build_dir / (PRODUCT + ".tmp")
        shutil.copy2(tree / PRODUCT, tmp)
        tmp.replace(product)
        stamp.write_text(key + "\n")
    return product
