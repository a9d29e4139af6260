"""Pedal position -> clamp load of a diaphragm-spring clutch, read from a table.

A pedal curve is a CSV table ``pedal_position [1],clamp_load [N]``: pedal positions
strictly increasing from 0 (released, full clamp load) to 1 (fully depressed, clutch
open), clamp loads >= 0 and not increasing with pedal travel. Between rows the clamp load
is interpolated linearly. Shipped curves live in ``clutch_driver_input/data/pedal_curves/``;
each file's header says where its numbers come from. The file is read and checked by
``profile_reader.load_pedal_curve``.
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np


PEDAL_CURVE_COLUMNS = (('pedal_position', '1'), ('clamp_load', 'N'))
PEDAL_CURVE_DIR = Path(__file__).resolve().parent / 'data' / 'pedal_curves'
DEFAULT_PEDAL_CURVE = 'diaphragm_spring_10kN'


@dataclass(frozen=True)
class PedalCurve:
    """``pedal_position`` and ``clamp_load_N``: ndarrays of shape (n,), n >= 2."""

    path: str
    pedal_position: np.ndarray
    clamp_load_N: np.ndarray

    def clamp_load_at(self, pedal_position):
        """Clamp load [N] at pedal positions (array or scalar in [0, 1]), linear between rows."""
        return np.interp(pedal_position, self.pedal_position, self.clamp_load_N)


def shipped_pedal_curve(name):
    """Path of the shipped pedal curve ``name`` (file ``data/pedal_curves/<name>.csv``)."""
    path = PEDAL_CURVE_DIR / f'{name}.csv'
    if not path.is_file():
        names = sorted(p.stem for p in PEDAL_CURVE_DIR.glob('*.csv'))
        raise ValueError(f"no shipped pedal curve '{name}'; shipped: {', '.join(names)}")
    return path
