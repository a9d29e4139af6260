"""Driveline topology: inertias, shafts, gear pairs and the clutch, read from YAML.

The driveline is data, not code. A topology file lists physical inertias,
torsional shafts (k, c) between two inertias, rigid gear pairs and the clutch. Every
inertia that is not the input of a gear pair is a generalised coordinate; a gear input
turns with ratio x its output (Gkinis et al. 2019, Eqs. 10-11: theta4 = n1 theta5,
theta6 = n2 theta7). So the paper's powertrain has the 9 coordinates theta1, 2, 3, 5, 7,
8, 9, 10, 11 of Eqs. 1-9.

The mass, stiffness and damping matrices are assembled from the energy expressions
    T = 1/2 sum_b I_b (r_b qdot_c(b))^2,   V = 1/2 sum_s k_s (r_a q_a - r_b q_b)^2,
    D = 1/2 sum_s c_s (r_a qdot_a - r_b qdot_b)^2 (Rayleigh dissipation),
so they are symmetric by construction. The printed Appendix A matrices deviate:
  - A1 is announced 10x10 but the system has 9 coordinates;
  - A2/A3 row 4, column 3 is printed +n1 c2 / +n1 k2: from V it is -n1 k2 (the
    matrices must be symmetric, row 3 column 4 is printed -n1 k2);
  - Eqs. 4-5 (and 15-16) print -n1 (k2 (theta3 - theta4) - c2 (...)): the inner minus
    sign is a slip; from V and D the term is -n1 (k2 (theta3 - theta4) + c2 (...)),
    likewise -n2 (k3 (.) + c3 (.)).
  - A5/A6 row 3, column 2 is printed +n1 c2 / +n1 k2: -n1 c2 / -n1 k2 from the energy.
"""
from dataclasses import dataclass

import numpy as np

from clutch_common import yaml_cache


class TopologyError(ValueError):
    """A topology file that does not describe a valid driveline."""


@dataclass(frozen=True)
class Shaft:
    name: str
    a: str                  # inertia at one end
    b: str                  # inertia at the other end
    stiffness: float        # k [N m/rad]
    damping: float          # c [N m s/rad]


@dataclass(frozen=True)
class Topology:
    """A validated driveline description (names and values, no matrices)."""

    source: str
    inertias: dict          # name -> inertia [kg m^2], in file order
    shafts: tuple           # of Shaft
    gears: tuple            # of (name, input, output, ratio [-])
    clutch_driving: str
    clutch_driven: str
    engine_torque_on: str
    road_load_on: tuple     # inertia names sharing the road load equally

    @property
    def coordinate_of(self):
        """Map inertia name -> (coordinate name, ratio): angle(inertia) = ratio * q."""
        gear_of_input = {g[1]: g for g in self.gears}
        resolved = {}
        for name in self.inertias:
            ratio, body, seen = 1.0, name, {name}
            while body in gear_of_input:
                _, _, output, n = gear_of_input[body]
                ratio *= n
                body = output
                if body in seen:
                    raise TopologyError(f'gear pairs form a loop through {body!r}')
                seen.add(body)
            resolved[name] = (body, ratio)
        return resolved

    @property
    def coordinates(self):
        """Names of the generalised coordinates, in file order."""
        gear_inputs = {g[1] for g in self.gears}
        return [name for name in self.inertias if name not in gear_inputs]


def _entries(data, key, where):
    """The list under key (absent or null = empty); each entry must be a mapping."""
    entries = data.get(key) or []
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise TopologyError(f'{where}: {key} must be a list of mappings')
    return entries


def _name(value, what, where):
    if not isinstance(value, str) or not value:
        raise TopologyError(f'{where}: {what} must name an inertia, got {value!r}')
    return value


def _require(mapping, key, where, kind=None):
    if not isinstance(mapping, dict) or key not in mapping:
        raise TopologyError(f'{where}: missing {key!r}')
    value = mapping[key]
    if kind is float:
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise TopologyError(f'{where}: {key!r} must be a number, got {value!r}') from None
        if not np.isfinite(value):
            raise TopologyError(f'{where}: {key!r} must be finite, got {value!r}')
    return value


def parse_topology(data, where='topology'):
    """Validate a topology mapping (as read from YAML) and return a Topology."""
    if not isinstance(data, dict):
        raise TopologyError(f'{where}: expected a mapping at the top level')
    raw_inertias = _require(data, 'inertias', where)
    if not isinstance(raw_inertias, dict) or not raw_inertias:
        raise TopologyError(f'{where}: inertias must be a non-empty mapping name -> [kg m^2]')
    inertias = {}
    for name, value in raw_inertias.items():
        inertia = _require({'v': value}, 'v', f'{where}: inertia {name!r}', float)
        if inertia <= 0.0:
            raise TopologyError(f'{where}: inertia {name!r} must be > 0 kg m^2, got {inertia}')
        inertias[str(name)] = inertia

    def known(name, what):
        name = _name(name, what, where)
        if name not in inertias:
            raise TopologyError(f'{where}: {what} refers to missing inertia {name!r}')
        return name

    shafts = []
    for i, s in enumerate(_entries(data, 'shafts', where)):
        label = f'{where}: shaft {i} ({s.get("name", "?")})'
        between = _require(s, 'between', label)
        if not isinstance(between, (list, tuple)) or len(between) != 2:
            raise TopologyError(f'{label}: between must list two inertias')
        a, b = (known(n, label) for n in between)
        if a == b:
            raise TopologyError(f'{label}: connects {a!r} to itself')
        k = _require(s, 'stiffness [N m/rad]', label, float)
        c = _require(s, 'damping [N m s/rad]', label, float)
        if k < 0 or c < 0:
            raise TopologyError(f'{label}: stiffness and damping must be >= 0')
        shafts.append(Shaft(str(s.get('name', f'shaft{i}')), a, b, k, c))

    gears, inputs = [], set()
    for i, g in enumerate(_entries(data, 'gears', where)):
        label = f'{where}: gear pair {i} ({g.get("name", "?")})'
        gin = known(_require(g, 'input', label), label)
        gout = known(_require(g, 'output', label), label)
        ratio = _require(g, 'ratio [-]', label, float)
        if ratio == 0.0:
            raise TopologyError(f'{label}: ratio must be non-zero')
        if gin in inputs:
            raise TopologyError(f'{label}: {gin!r} is already the input of another gear pair')
        if gin == gout:
            raise TopologyError(f'{label}: input and output are the same inertia')
        inputs.add(gin)
        gears.append((str(g.get('name', f'gear{i}')), gin, gout, ratio))

    clutch = _require(data, 'clutch', where)
    driving = known(_require(clutch, 'driving', f'{where}: clutch'), 'the clutch')
    driven = known(_require(clutch, 'driven', f'{where}: clutch'), 'the clutch')
    if driving == driven:
        raise TopologyError(f'{where}: the clutch connects {driving!r} to itself')
    if driving in inputs or driven in inputs:
        raise TopologyError(f'{where}: the clutch must act on coordinates, not on a gear input')
    engine = known(_require(data, 'engine_torque_on', where), 'engine_torque_on')
    road_names = data.get('road_load_on') or []
    if not isinstance(road_names, list):
        raise TopologyError(f'{where}: road_load_on must be a list of inertias')
    road = tuple(known(n, 'road_load_on') for n in road_names)

    topology = Topology(str(data.get('source', '')), inertias, tuple(shafts), tuple(gears),
                        driving, driven, engine, road)
    topology.coordinate_of  # raises on gear loops
    _check_connected(topology, where)
    return topology


def _check_connected(topology, where):
    """Every inertia must be reachable from the engine through shafts, gears and clutch."""
    links = {name: set() for name in topology.inertias}
    edges = [(s.a, s.b) for s in topology.shafts] + [(g[1], g[2]) for g in topology.gears]
    edges.append((topology.clutch_driving, topology.clutch_driven))
    for a, b in edges:
        links[a].add(b)
        links[b].add(a)
    reached, todo = set(), [topology.engine_torque_on]
    while todo:
        name = todo.pop()
        if name not in reached:
            reached.add(name)
            todo.extend(links[name] - reached)
    missing = [name for name in topology.inertias if name not in reached]
    if missing:
        raise TopologyError(f'{where}: the driveline is not connected: {", ".join(missing)} '
                            f'cannot be reached from {topology.engine_torque_on!r}')


def load_topology(path):
    """Read and validate a topology YAML file."""
    return parse_topology(yaml_cache.read(path, TopologyError), where=str(path))


@dataclass(frozen=True)
class Matrices:
    """Mass, stiffness and damping of one configuration; symmetric, shape (n, n)."""

    names: list
    mass: np.ndarray        # [kg m^2]
    stiffness: np.ndarray   # [N m/rad]
    damping: np.ndarray     # [N m s/rad]


def assemble(topology, shaft_damping=None):
    """Matrices of the slipping configuration, from the energy expressions (module doc).

    shaft_damping : optional sequence of c [N m s/rad] per shaft replacing the file's.
    """
    names = topology.coordinates
    index = {name: i for i, name in enumerate(names)}
    coord = topology.coordinate_of
    n = len(names)
    mass = np.zeros((n, n))
    stiffness = np.zeros((n, n))
    damping = np.zeros((n, n))
    for body, inertia in topology.inertias.items():
        c, r = coord[body]
        mass[index[c], index[c]] += inertia * r * r
    for j, shaft in enumerate(topology.shafts):
        g = np.zeros(n)
        ca, ra = coord[shaft.a]
        cb, rb = coord[shaft.b]
        g[index[ca]] += ra
        g[index[cb]] -= rb
        c = shaft.damping if shaft_damping is None else shaft_damping[j]
        stiffness += shaft.stiffness * np.outer(g, g)
        damping += c * np.outer(g, g)
    return Matrices(names, mass, stiffness, damping)


def lock_transform(topology):
    """T (n x n-1) with q = T q_locked: the clutch's driven coordinate moves with the driving one.

    The locked matrices are T^T M T etc. (Eqs. 13-20, Appendix A4-A6).
    """
    names = topology.coordinates
    keep = [name for name in names if name != topology.clutch_driven]
    transform = np.zeros((len(names), len(keep)))
    for j, name in enumerate(keep):
        transform[names.index(name), j] = 1.0
    transform[names.index(topology.clutch_driven), keep.index(topology.clutch_driving)] = 1.0
    return keep, transform


def assemble_locked(topology, shaft_damping=None):
    """Matrices of the locked configuration (driving and driven clutch halves lumped)."""
    full = assemble(topology, shaft_damping)
    keep, t = lock_transform(topology)
    return Matrices(keep, t.T @ full.mass @ t, t.T @ full.stiffness @ t, t.T @ full.damping @ t)
