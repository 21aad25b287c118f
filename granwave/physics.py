"""The scene's closed-form physics: plate motion, Γ → A, linear spring-dashpot collisions.

Every fact here has exactly one home. CGS units throughout (cm, g, s, dyn).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

#: The plate's phase convention, recorded with every run. LAMMPS ``fix wall/gran ... wiggle``
#: moves the wall as A (1 - cos 2πft) from the moment the fix is defined; the vibrate deck
#: defines it at t = 0, so this is the plate position in the lab frame.
PLATE_PHASE_CONVENTION = "y_plate(t) = A * (1 - cos(2*pi*f*t)), t = 0 at the start of vibration"


def plate_amplitude(gamma: float, f: float, g: float) -> float:
    """Plate amplitude A (cm) for a dimensionless peak acceleration Γ.

    Γ = 4π² A f² / g (the standard definition; the source's printed 4π A f²/g is read as a
    typo). This is the one place where Γ becomes A.

    Parameters
    ----------
    gamma : float
        Dimensionless peak acceleration Γ.
    f : float
        Frequency (Hz).
    g : float
        Gravitational acceleration (cm/s²).
    """
    return gamma * g / (4.0 * math.pi**2 * f**2)


def peak_plate_speed(amplitude: float, f: float) -> float:
    """Peak plate speed 2πAf (cm/s): the unit every velocity observable is divided by."""
    return 2.0 * math.pi * amplitude * f


def plate_position(t: ArrayLike, amplitude: float, f: float) -> np.ndarray:
    """Plate height (cm) at times ``t`` (s), following :data:`PLATE_PHASE_CONVENTION`."""
    return amplitude * (1.0 - np.cos(2.0 * np.pi * f * np.asarray(t, dtype=float)))


def plate_velocity(t: ArrayLike, amplitude: float, f: float) -> np.ndarray:
    """Plate velocity (cm/s) at times ``t`` (s): the time derivative of :func:`plate_position`."""
    w = 2.0 * np.pi * f
    return amplitude * w * np.sin(w * np.asarray(t, dtype=float))


def disk_mass(radius: ArrayLike, areal_density: float) -> np.ndarray:
    """Mass (g) of 2-D disks of ``radius`` (cm) and ``areal_density`` (g/cm²): ρ π a²."""
    return areal_density * np.pi * np.asarray(radius, dtype=float) ** 2


def reduced_mass(m1: float, m2: float | None) -> float:
    """m_e = m1 m2 / (m1 + m2); ``m2=None`` is a wall (infinite mass), giving m_e = m1."""
    return m1 if m2 is None else m1 * m2 / (m1 + m2)


def contact_time(k_n: float, gamma_n: float, m_e: float) -> float:
    """Duration (s) of a linear spring-dashpot collision: π / sqrt(k_n/m_e − γ_n²/4).

    The equation of the overlap δ is m_e δ'' = −k_n δ − γ_n m_e δ' (mass-scaled damping,
    docs/model.md), i.e. an underdamped oscillator; the contact ends after half a period.
    """
    w2 = k_n / m_e - 0.25 * gamma_n**2
    if w2 <= 0.0:
        raise ValueError(f"overdamped contact: k_n/m_e = {k_n / m_e:g} <= gamma_n^2/4")
    return math.pi / math.sqrt(w2)


def restitution(k_n: float, gamma_n: float, m_e: float) -> float:
    """Normal restitution coefficient exp(−γ_n t_c / 2) of the linear spring-dashpot."""
    return math.exp(-0.5 * gamma_n * contact_time(k_n, gamma_n, m_e))
