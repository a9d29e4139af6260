"""Natural frequencies and mode shapes (Eqs. 24-25) and proportional damping (Eqs. 21-23).

Undamped eigenproblem K phi = omega^2 M phi of the slipping configuration (clutch halves
free) and of the locked one (halves lumped, Appendix A4-A6), with the matrices assembled
from the energy expressions (topology.py). Rigid-body modes have omega = 0.
"""
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from .topology import assemble, assemble_locked

#: Natural frequencies below this are rigid-body modes (round-off of zero) [Hz].
RIGID_TOL_HZ = 1e-3


@dataclass(frozen=True)
class Modes:
    names: list                # coordinate names
    frequencies_hz: np.ndarray  # shape (n,), ascending [Hz]
    shapes: np.ndarray          # shape (n, n), column j = mode j, mass-normalised


def natural_modes(matrices):
    """Solve Det(K - omega^2 M) = 0 (Eq. 24) and (K - omega^2 M) phi = 0 (Eq. 25)."""
    eigenvalues, shapes = eigh(matrices.stiffness, matrices.mass)
    eigenvalues = np.clip(eigenvalues, 0.0, None)          # rigid modes: round-off negatives
    return Modes(list(matrices.names), np.sqrt(eigenvalues) / (2 * np.pi), shapes)


def slipping_modes(topology):
    return natural_modes(assemble(topology))


def locked_modes(topology):
    return natural_modes(assemble_locked(topology))


def elastic_frequencies_hz(modes, rigid_tol_hz=RIGID_TOL_HZ):
    """The non-zero natural frequencies [Hz], ascending."""
    return modes.frequencies_hz[modes.frequencies_hz > rigid_tol_hz]


def proportional_beta(topology, damping_ratio, mode):
    """beta = 2 zeta / omega_n (Eq. 23) of elastic mode `mode` (1 = lowest) of the slipping system."""
    elastic = elastic_frequencies_hz(slipping_modes(topology))
    if not 1 <= mode <= elastic.size:
        raise ValueError(f'damping mode must be 1..{elastic.size} (elastic modes of the '
                         f'slipping driveline), got {mode}')
    return 2.0 * damping_ratio / (2 * np.pi * elastic[mode - 1])


def proportional_shaft_damping(topology, damping_ratio, mode):
    """c_s = beta k_s for every shaft, so that C = beta K (Eq. 22; alpha = 0, Eq. 21)."""
    beta = proportional_beta(topology, damping_ratio, mode)
    return [beta * s.stiffness for s in topology.shafts]
