"""Operating maps of a sweep as PNG figures (matplotlib, Agg backend).

One figure per output: ``map_<output>_<y>_vs_<x>.png``. A grid sweep is a heat map of the
cells (region.py: the output aggregated over the other axes or at their fixed values)
with contour lines; a random / Latin-hypercube sweep is a filled contour through its
points with the points on it. The operating region (region.py) is drawn on every map:
its boundary in REGION_COLOUR along the edges of the cells inside (grid) or those points
ringed in it (sample), the cells outside hatched; the region's ranges are written into the
PNG's Description text as well. Text and bool axes are placed at equal steps with their
values as tick labels. No rclpy here.
"""
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from clutch_bringup.sweep.region import MapInputError, map_data, region_lines  # noqa: E402
from clutch_bringup.sweep.store import read_manifest, read_rows  # noqa: E402

REGION_COLOUR = '#ff00ff'
REGION_WIDTH = 3.0


def _positions(values):
    """(positions, tick labels or None): numbers as they are, text at 0, 1, 2, ..."""
    if values.dtype.kind in 'fiu':
        return values.astype(float), None
    return np.arange(len(values), dtype=float), [str(v) for v in values]


def _edges(centres):
    """Cell edges around sorted cell centres (half-way between, half a step beyond the ends)."""
    if len(centres) == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])


def _region_edges(inside, x_edges, y_edges):
    """Segments of the boundary of the inside cells (edges between inside and outside)."""
    ny, nx = inside.shape
    padded = np.pad(inside, 1)
    segments = []
    for j, i in zip(*np.nonzero(inside)):
        x0, x1, y0, y1 = x_edges[i], x_edges[i + 1], y_edges[j], y_edges[j + 1]
        if not padded[j + 1, i]:
            segments.append([(x0, y0), (x0, y1)])
        if not padded[j + 1, i + 2]:
            segments.append([(x1, y0), (x1, y1)])
        if not padded[j, i + 1]:
            segments.append([(x0, y0), (x1, y0)])
        if not padded[j + 2, i + 1]:
            segments.append([(x0, y1), (x1, y1)])
    return segments


def _draw_grid(ax, data, z, inside):
    x, x_labels = _positions(data.x_values)
    y, y_labels = _positions(data.y_values)
    x_edges, y_edges = _edges(x), _edges(y)
    mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(z), shading='flat', cmap='viridis')
    if min(z.shape) >= 2 and np.isfinite(z).sum() >= 4 and np.nanmax(z) > np.nanmin(z):
        lines = ax.contour(x, y, np.ma.masked_invalid(z), colors='white', linewidths=0.6)
        ax.clabel(lines, fontsize='x-small')
    if inside is not None:
        for j, i in zip(*np.nonzero(~inside)):
            ax.add_patch(Rectangle((x_edges[i], y_edges[j]), x_edges[i + 1] - x_edges[i],
                                   y_edges[j + 1] - y_edges[j], fill=False, hatch='//',
                                   edgecolor='0.35', linewidth=0))
        ax.add_collection(LineCollection(_region_edges(inside, x_edges, y_edges),
                                         colors=REGION_COLOUR, linewidths=REGION_WIDTH))
    for labels, setter, where in ((x_labels, ax.set_xticks, x), (y_labels, ax.set_yticks, y)):
        if labels is not None:
            setter(where, labels)
    return mesh


def _draw_points(ax, data, z, inside):
    x, x_labels = _positions(data.x_values)
    y, y_labels = _positions(data.y_values)
    finite = np.isfinite(z)
    mesh = None
    if finite.sum() >= 3 and x_labels is None and y_labels is None and np.ptp(z[finite]) > 0:
        try:
            mesh = ax.tricontourf(x[finite], y[finite], z[finite], levels=12, cmap='viridis')
        except (ValueError, RuntimeError):      # collinear points: no triangulation
            mesh = None
    ax.margins(0.05)
    scatter = ax.scatter(x, y, c=np.ma.masked_invalid(z), cmap='viridis', edgecolors='k', s=30, zorder=3)
    if inside is not None and inside.any():
        ax.scatter(x[inside], y[inside], facecolors='none', edgecolors=REGION_COLOUR,
                   linewidths=REGION_WIDTH, s=140, zorder=4)
    return mesh or scatter


def draw_maps(data, spec, out_dir):
    """One PNG per output of data (region.MapData) under spec (file.MapSpec) in
    out_dir; returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    inside = data.region(spec.limits) if spec.limits else None
    description = '\n'.join(region_lines(data, spec)) if spec.limits else 'no limits given'
    others = ', '.join(f'{k} = {v}' for k, v in (spec.fixed or {}).items()) or (
        f'{spec.aggregate} over the other axes' if data.grid else 'each point, the other axes vary')
    paths = []
    for name, z in data.outputs.items():
        fig, ax = plt.subplots(figsize=(7.5, 5.5))
        mesh = (_draw_grid if data.grid else _draw_points)(ax, data, z, inside)
        if np.isfinite(z).any():
            fig.colorbar(mesh, ax=ax, label=name)
        ax.set_xlabel(data.x)
        ax.set_ylabel(data.y)
        ax.set_title(f'{name}\n({others}; {data.rows} rows)', fontsize='medium')
        if inside is not None:
            limits = ', '.join(f'{k} <= {v:g}' for k, v in spec.limits.items())
            ax.legend(handles=[Line2D([], [], color=REGION_COLOUR, linewidth=REGION_WIDTH,
                                      label=f'operating region: {limits}')],
                      loc='upper center', bbox_to_anchor=(0.5, -0.12), fontsize='small', frameon=False)
        fig.tight_layout()
        path = out_dir / f'map_{name}_{data.y}_vs_{data.x}.png'
        fig.savefig(path, dpi=100, metadata={'Description': description})
        plt.close(fig)
        paths.append(path)
    return paths


def maps_of_results(directory, spec, out_dir=None):
    """Draw the maps of a results directory under spec (file.MapSpec) into out_dir
    (default DIRECTORY/maps); returns (paths, region lines or [])."""
    manifest = read_manifest(directory)
    table = read_rows(directory)
    if table is None or not table.num_rows:
        raise MapInputError(f'{directory}: no rows yet')
    columns = table.to_pydict()
    for name, value in (spec.fixed or {}).items():
        if value not in columns[name]:
            shown = ', '.join(str(v) for v in sorted(set(columns[name]), key=str))
            raise MapInputError(f'{directory}: no row has {name} = {value!r} (values: {shown})')
    data = map_data(columns, spec, manifest['outputs'], manifest['sampling'] == 'grid')
    if not data.rows:
        raise MapInputError(f'{directory}: every row at these values failed (see the error column)')
    paths = draw_maps(data, spec, out_dir or Path(directory) / 'maps')
    return paths, region_lines(data, spec) if spec.limits else []
