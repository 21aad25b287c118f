"""What differs between the simulation engines, one record each.

The stages (decks/stages.py), the verification scenes (decks/verification.py), the engine
runner (decks/engine.py), the config's checks (granwave/checks.py) and the default frame
(granwave/scene.py) read these records and nothing else about an engine. A third engine is
one :class:`Engine` in :data:`ENGINES`, its name in schema.yaml's ``engine.name`` enum, and
one template folder with the ``relax``, ``vibrate`` and ``disks`` decks.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Engine:
    """One simulation engine: its decks, its command line and what it cannot do."""

    name: str
    #: Folder of its deck templates under templates/ ("" for the top level).
    templates: str
    #: Suffix of its templates (``relax<suffix>.j2``) and of the rendered decks.
    suffix: str
    #: Whether its dump is written gzipped by the engine itself (else compressed after).
    gzip_dump: bool
    #: The frames its vibrated run can use (engine.frame), and why the others are not.
    frames: tuple[str, ...]
    frames_why: str = ""
    #: The contact.shear_history rules it runs, and why not the others.
    shear_histories: tuple[str, ...] = ("rescaled", "total")
    shear_histories_why: str = ""
    #: Whether its vibrate deck can dump per-disk forces and contacts
    #: (vibrate.contact_forces), and why not.
    contact_forces: bool = False
    contact_forces_why: str = ""
    #: Whether a run can restart from its own checkpoints (vibrate.checkpoint_periods).
    checkpoints: bool = False
    #: The most MPI ranks one run can use (None: any).
    max_ranks: int | None = None
    #: The executable, looked up beside the interpreter and on PATH (decks/engine.py).
    executable: str = ""
    #: The PyPI package whose own binary (and MPICH) is started directly, if any.
    wheel: str | None = None
    #: Arguments added to every command line, after ``-in -log -screen``.
    extra_args: tuple[str, ...] = ()
    #: Environment variables set for every run.
    env: dict[str, str] = field(default_factory=dict)
    #: How to install it, for the message when it is missing.
    install: str = ""

    def template(self, deck: str) -> str:
        """The template of ``deck`` ("relax", "vibrate" or "disks") for this engine."""
        name = f"{deck}{self.suffix}.j2"
        return f"{self.templates}/{name}" if self.templates else name

    def deck_file(self, stem: str) -> str:
        """The rendered deck's file name: ``relax.lmp``, ``vibrate.lig`` …"""
        return f"{stem}{self.suffix}"

    @property
    def dump_part(self) -> str:
        """The vibrate dump's name while the engine writes it."""
        return "dump.part.gz" if self.gzip_dump else "dump.part"


ENGINES: dict[str, Engine] = {
    "lammps": Engine(
        name="lammps", templates="", suffix=".lmp", gzip_dump=True,
        frames=("lab", "plate"), checkpoints=True, contact_forces=True, executable="lmp",
        wheel="lammps",
        extra_args=("-nocite",), install="pip install -e . (the pinned lammps wheel)"),
    "liggghts": Engine(
        name="liggghts", templates="liggghts", suffix=".lig", gzip_dump=False,
        frames=("plate",), frames_why="its primitive walls cannot move", max_ranks=1,
        shear_histories=("rescaled",),
        contact_forces_why=("granwave's LIGGGHTS vibrate deck has no per-disk contact "
                            "output (its contacts are meshed walls and the deck is kept to "
                            "what the cross-engine comparison runs)"),
        shear_histories_why=("the total-shear rule is built only as a LAMMPS plugin "
                             "(plugins/totalshear); LIGGGHTS's own tangential history "
                             "resets the stored displacement at the Coulomb limit, and "
                             "granwave has no LIGGGHTS build of the source's rule"),
        executable="liggghts", install="apt-get install -y liggghts",
        # Open MPI as a singleton that starts no orted and opens no network transports:
        # about 0.3 s less per start (bench/engine.py)
        env={"OMPI_MCA_ess_singleton_isolated": "1", "OMPI_MCA_btl": "self",
             "OMPI_MCA_pml": "ob1"}),
}


def engine(name: str) -> Engine:
    """The record of the engine called ``name`` (a config's ``engine.name``)."""
    return ENGINES[name]
