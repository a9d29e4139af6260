"""Parameter set of the clutch thermal network, read from a YAML file named after its source.

The shipped set is ``data/gkinis2019_thermal.yaml`` (Gkinis et al. 2019, Tables A2 and A4,
plus the documented assumptions that stand in for the paper's unavailable ref. [21]).
All fields are SI (temperatures in degC), their unit in the name.

A lining between new and worn (lining state s in [0, 1], 0 = new, 1 = worn, spelled as in
clutch_common.lining_state: a number or 'state:0.3'): ASSUMPTION, the paper measures only the
two ends; the three Table A2 properties (conductivity, specific heat, diffusivity) are each
interpolated linearly, (1 - s) * new + s * worn, exactly the new and the worn values at
s = 0 and 1; the density follows from them (rho = k / (alpha c)) as at the two ends.
"""
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from clutch_common import yaml_cache
from clutch_common.lining_state import (LiningStateError, between_new_and_worn, lining_state,
                                        lining_state_name)

DEFAULT_PARAMETERS = Path(__file__).resolve().parent / 'data' / 'gkinis2019_thermal.yaml'


class ThermalParameterError(ValueError):
    """A parameter file or override that cannot describe a thermal network."""


@dataclass(frozen=True)
class ThermalParameters:
    """One complete parameter set (one lining). See the YAML file for sources and reasons."""

    lining: str
    lining_conductivity_W_mK: float
    lining_specific_heat_J_kgK: float
    lining_diffusivity_m2_s: float
    steel_density_kg_m3: float
    steel_specific_heat_J_kgK: float
    steel_conductivity_W_mK: float
    friction_surfaces: int
    lining_inner_radius_m: float
    lining_outer_radius_m: float
    lining_thickness_m: float
    pressure_plate_inner_radius_m: float
    pressure_plate_outer_radius_m: float
    pressure_plate_thickness_m: float
    flywheel_inner_radius_m: float
    flywheel_outer_radius_m: float
    flywheel_thickness_m: float
    heat_partition_to_lining: Optional[float]
    contact_conductance_W_m2K: float
    crankshaft_conductance_W_K: float
    clutch_cover_conductance_W_K: float
    natural_convection_W_m2K: float
    fixed_convection_W_m2K: Optional[float]
    air_conductivity_W_mK: float
    air_kinematic_viscosity_m2_s: float
    air_prandtl: float
    initial_temperature_C: float
    ambient_temperature_C: float
    engine_compartment_temperature_C: float

    @property
    def lining_density_kg_m3(self):
        """rho = k / (alpha c) from Table A2 [kg/m^3]."""
        return self.lining_conductivity_W_mK / (
            self.lining_diffusivity_m2_s * self.lining_specific_heat_J_kgK)

    def validate(self):
        """Raise ThermalParameterError naming the first field that is not usable."""
        if self.friction_surfaces != 2:
            raise ThermalParameterError(
                f'friction_surfaces must be 2 (one interface each side of the disc, '
                f'Eq. 33), got {self.friction_surfaces}')
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ('lining', 'friction_surfaces') or (value is None and field.name in NULLABLE):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ThermalParameterError(f'{field.name} must be a finite number, got {value!r}')
            if not field.name.endswith('_C') and value < 0.0:
                raise ThermalParameterError(f'{field.name} must be >= 0, got {value}')
        if self.heat_partition_to_lining is not None and not 0.0 <= self.heat_partition_to_lining <= 1.0:
            raise ThermalParameterError(
                f'heat_partition_to_lining must be in [0, 1] or None, got {self.heat_partition_to_lining}')
        for body in ('lining', 'pressure_plate', 'flywheel'):
            inner = getattr(self, f'{body}_inner_radius_m')
            outer = getattr(self, f'{body}_outer_radius_m')
            if not 0.0 <= inner < outer:
                raise ThermalParameterError(
                    f'{body} radii must satisfy 0 <= inner < outer, got {inner} and {outer} m')
        for name in ('lining_conductivity_W_mK', 'lining_specific_heat_J_kgK',
                     'lining_diffusivity_m2_s', 'steel_density_kg_m3', 'steel_specific_heat_J_kgK',
                     'steel_conductivity_W_mK', 'lining_thickness_m', 'pressure_plate_thickness_m',
                     'flywheel_thickness_m', 'contact_conductance_W_m2K',
                     'air_kinematic_viscosity_m2_s'):
            if getattr(self, name) <= 0.0:
                raise ThermalParameterError(f'{name} must be > 0, got {getattr(self, name)}')
        return self


#: fields where null selects a rule instead of a number (see the YAML)
NULLABLE = ('heat_partition_to_lining', 'fixed_convection_W_m2K')


def _value(entry):
    """A printed value is a number; an assumption is {value: ..., reason: ...}."""
    return entry['value'] if isinstance(entry, dict) else entry


#: the Table A2 properties of a lining, as keyed under ``linings:``
LINING_PROPERTIES = ('thermal conductivity [W/(m K)]', 'specific heat [J/(kg K)]',
                     'thermal diffusivity [m^2/s]')


def _lining_properties(path, linings, lining):
    """(name, {LINING_PROPERTIES: value}) of a key under ``linings:`` or of a lining state."""
    if isinstance(lining, str) and lining in linings:
        return lining, linings[lining]
    try:
        state = lining_state(lining)
    except LiningStateError as error:
        raise ThermalParameterError(f'{path}: {error}') from None
    if state is None:
        raise ThermalParameterError(
            f'{path}: unknown lining {lining!r}; the file has {sorted(linings)} '
            "or a lining state between 'new' and 'worn' ('state:0.3')")
    if 'new' not in linings or 'worn' not in linings:
        raise ThermalParameterError(f'{path}: lining {lining!r} needs the linings new and worn')
    return lining_state_name(state), {
        key: between_new_and_worn(linings['new'][key], linings['worn'][key], state)
        for key in LINING_PROPERTIES}


def load_parameters(path=None, lining='new', **overrides):
    """Read a parameter file and pick one lining.

    Parameters
    ----------
    path : str or Path, optional
        YAML parameter file; the shipped Gkinis (2019) set when None.
    lining : str or float
        Key under ``linings:`` ('new' or 'worn' in the shipped file), or a lining state
        in [0, 1] (a number or 'state:0.3'; module doc), named by lining_state_name.
    **overrides
        Any ThermalParameters field by name, e.g. ``ambient_temperature_C=30.0``.

    Raises ThermalParameterError with the file and the problem.
    """
    path = Path(path) if path else DEFAULT_PARAMETERS
    try:
        data = yaml_cache.read(path, ThermalParameterError)
        name, lin = _lining_properties(path, data['linings'], lining)
        steel, geo = data['steel'], data['geometry']
        ass, cond = data['assumptions'], data['conditions']
        conductivity, specific_heat, diffusivity = (lin[key] for key in LINING_PROPERTIES)
        values = dict(
            lining=name,
            lining_conductivity_W_mK=conductivity,
            lining_specific_heat_J_kgK=specific_heat,
            lining_diffusivity_m2_s=diffusivity,
            steel_density_kg_m3=steel['density [kg/m^3]'],
            steel_specific_heat_J_kgK=steel['specific heat [J/(kg K)]'],
            steel_conductivity_W_mK=steel['thermal conductivity [W/(m K)]'],
            friction_surfaces=geo['number of friction surfaces [-]'],
            lining_inner_radius_m=geo['lining inner radius [m]'],
            lining_outer_radius_m=geo['lining outer radius [m]'],
            lining_thickness_m=geo['lining thickness [m]'],
            pressure_plate_inner_radius_m=geo['pressure plate inner radius [m]'],
            pressure_plate_outer_radius_m=geo['pressure plate outer radius [m]'],
            pressure_plate_thickness_m=geo['pressure plate thickness [m]'],
            flywheel_inner_radius_m=geo['flywheel inner radius [m]'],
            flywheel_outer_radius_m=geo['flywheel outer radius [m]'],
            flywheel_thickness_m=geo['flywheel thickness [m]'],
            heat_partition_to_lining=_value(ass['heat partition to lining [-]']),
            contact_conductance_W_m2K=_value(ass['contact conductance lining-steel [W/(m^2 K)]']),
            crankshaft_conductance_W_K=_value(ass['crankshaft conductance [W/K]']),
            clutch_cover_conductance_W_K=_value(ass['clutch cover conductance [W/K]']),
            natural_convection_W_m2K=_value(ass['natural convection coefficient [W/(m^2 K)]']),
            fixed_convection_W_m2K=_value(ass['fixed convection coefficient [W/(m^2 K)]']),
            air_conductivity_W_mK=_value(ass['air thermal conductivity [W/(m K)]']),
            air_kinematic_viscosity_m2_s=_value(ass['air kinematic viscosity [m^2/s]']),
            air_prandtl=_value(ass['air Prandtl number [-]']),
            initial_temperature_C=cond['initial temperature [degC]'],
            ambient_temperature_C=cond['ambient temperature [degC]'],
            engine_compartment_temperature_C=cond['engine compartment temperature [degC]'],
        )
    except (KeyError, TypeError) as error:
        raise ThermalParameterError(f'{path}: missing or malformed entry {error}') from None
    unknown = sorted(set(overrides) - set(values))
    if unknown:
        raise ThermalParameterError(
            f'unknown thermal parameter(s) {unknown}; valid names: {sorted(values)}')
    values.update(overrides)
    return ThermalParameters(**values).validate()
