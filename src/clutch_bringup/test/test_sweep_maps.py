"""Operating maps: cells aggregated over the other axes, the region inside the limits as
ranges, and PNGs that are written and show the region."""
import textwrap

import numpy as np
import pytest
from matplotlib.image import imread
from PIL import Image

from clutch_bringup.sweep import cli
from clutch_bringup.sweep.file import MapSpec
from clutch_bringup.sweep.maps import REGION_COLOUR, draw_maps
from clutch_bringup.sweep.region import map_data, region_lines

COLUMNS = {   # a 3 x 2 grid (a, b) with a third axis c of two values; one failed row
    'a': [1.0, 1.0, 2.0, 2.0, 3.0, 3.0] * 2,
    'b': [10.0, 20.0] * 3 * 2,
    'c': [0.0] * 6 + [1.0] * 6,
    'j': [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 2.0, 1.0, 3.5, None, 9.0, 0.5],
    'error': [''] * 11 + ['AxisError: something'],
}


def test_cells_aggregate_the_other_axes_and_the_region_is_the_worst_case():
    spec = MapSpec('a', 'b', 'max', {}, {'j': 3.5})
    data = map_data(COLUMNS, spec, ['j'], grid=True)
    assert list(data.x_values) == [1.0, 2.0, 3.0] and list(data.y_values) == [10.0, 20.0]
    # rows (a, b): (1,10) 1|2, (1,20) 2|1, (2,10) 3|3.5, (2,20) 4|None, (3,10) 5|9, (3,20) 6|(failed)
    np.testing.assert_array_equal(data.outputs['j'], [[2.0, 3.5, 9.0], [2.0, 4.0, 6.0]])
    np.testing.assert_array_equal(data.region({'j': 3.5}), [[True, True, False], [True, False, False]])
    assert region_lines(data, spec) == [
        'operating region (j <= 3.5; max over the other axes): 3 of 6 (b, a) cells',
        '  b = 10: a 1-2', '  b = 20: a 1', '  overall: a 1-2; b 10-20']
    mean = map_data(COLUMNS, MapSpec('a', 'b', 'mean'), ['j'], grid=True).outputs['j']
    np.testing.assert_array_equal(mean, [[1.5, 3.25, 7.0], [1.5, 4.0, 6.0]])
    fixed = map_data(COLUMNS, MapSpec('a', 'b', 'max', {'c': 1.0}), ['j'], grid=True)
    assert fixed.rows == 5 and np.isnan(fixed.outputs['j'][1, 1])   # no value there: outside any region


def test_the_region_is_drawn_only_when_limits_are_given(tmp_path):
    data = map_data(COLUMNS, MapSpec('a', 'b'), ['j'], grid=True)
    (with_region,) = draw_maps(data, MapSpec('a', 'b', 'max', {}, {'j': 3.5}), tmp_path / 'with')
    (without,) = draw_maps(data, MapSpec('a', 'b'), tmp_path / 'without')
    assert region_pixels(with_region) > 500 and region_pixels(without) == 0
    assert Image.open(with_region).text['Description'].startswith('operating region (j <= 3.5')


def sweep_file(tmp_path, body):
    path = tmp_path / 'map.yaml'
    path.write_text('sweep:\n  scenario: engagement_new\n' + textwrap.indent(textwrap.dedent(body), '  '))
    return path


def region_pixels(png):
    rgba = imread(png)
    target = np.array([int(REGION_COLOUR[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    return int(np.count_nonzero(np.all(np.abs(rgba[..., :3] - target) < 0.1, axis=-1)))


@pytest.fixture(scope='module')
def grid_results(tmp_path_factory):
    """A real 3 x 3 x 2 engagement sweep (serial), with its printed region."""
    tmp_path = tmp_path_factory.mktemp('grid')
    path = sweep_file(tmp_path, '''
        fixed: {duration_s: 0.45}
        axes:
          engagement_time_s: [0.3, 0.5, 0.7]
          lining_state: [0.0, 0.5, 1.0]
          engine_mean_torque_Nm: [200.0, 300.0]
        outputs: [judder_index_rad_s2, peak_disc_temperature_C]
        map:
          x: engagement_time_s
          y: lining_state
          limits: {judder_index_rad_s2: 350.0}
    ''')
    out = tmp_path / 'results'
    assert cli.main(['run', str(path), '-o', str(out), '--serial', '--no-progress', '--csv',
                     '--no-maps']) == 0
    return out


def test_each_outputs_map_shows_the_region_and_its_ranges_are_printed(grid_results, capsys):
    out = grid_results
    assert cli.main(['map', str(out)]) == 0                   # the sweep file's map block
    printed = capsys.readouterr().out.splitlines()
    maps = sorted((out / 'maps').glob('*.png'))
    assert [p.name for p in maps] == ['map_judder_index_rad_s2_lining_state_vs_engagement_time_s.png',
                                      'map_peak_disc_temperature_C_lining_state_vs_engagement_time_s.png']
    region = [line for line in printed if not line.startswith('map: ')]
    assert region[0].startswith('operating region (judder_index_rad_s2 <= 350; max over the other axes): ')
    assert region[1].startswith('  lining_state = 0: engagement_time_s ')
    for png in maps:
        assert region_pixels(png) > 500                       # the region's boundary is drawn
        assert Image.open(png).text['Description'] == '\n'.join(region)
    assert (out / 'results.csv').read_text().splitlines()[0].startswith('"point","engagement_time_s"')


def test_map_redraws_over_other_axes_fixed_or_without_limits(grid_results, capsys):
    out = grid_results
    fixed_dir, plain_dir = out / 'fixed', out / 'plain'
    assert cli.main(['map', str(out), '--x', 'lining_state', '--y', 'engine_mean_torque_Nm',
                     '--fix', 'engagement_time_s=0.5', '--limit', 'peak_disc_temperature_C=20.8',
                           '-o', str(fixed_dir)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith('operating region (peak_disc_temperature_C <= 20.8; max over the other axes, '
                                 'engagement_time_s = 0.5): ')
    assert all(region_pixels(p) > 0 for p in fixed_dir.glob('*.png'))
    assert cli.main(['map', str(out), '--limit', 'judder_index_rad_s2=1e9', '-o', str(plain_dir)]) == 0
    assert '9 of 9' in capsys.readouterr().out                  # every cell inside a huge limit
    assert cli.main(['map', str(out), '--x', 'lining_state', '--y', 'nosuch']) == 2
    assert f"sweep: error: {out}: y: 'nosuch' is not an axis of the sweep" in capsys.readouterr().err
    assert cli.main(['map', str(out), '--fix', 'lining_state=0.3', '--x', 'engagement_time_s',
                     '--y', 'engine_mean_torque_Nm']) == 2
    assert 'no row has lining_state = 0.3' in capsys.readouterr().err


def test_a_sampled_sweep_is_mapped_through_its_points(tmp_path, capsys):
    path = sweep_file(tmp_path, '''
        fixed: {duration_s: 0.4}
        axes:
          engagement_time_s: {from: 0.25, to: 0.6}
          lining_state: {from: 0.0, to: 1.0}
        sampling: latin_hypercube
        points: 8
        seed: 1
        outputs: [judder_index_rad_s2]
        map: {x: engagement_time_s, y: lining_state, limits: {judder_index_rad_s2: 400.0}}
    ''')
    assert cli.main(['run', str(path), '-o', str(tmp_path / 'out'), '--serial', '--no-progress']) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith('operating region (judder_index_rad_s2 <= 400; each point): ')
    inside = int(printed[0].split(': ')[-1].split(' of ')[0])
    assert 0 < inside < 8
    (png,) = (tmp_path / 'out' / 'maps').glob('*.png')
    assert cli.main(['map', str(tmp_path / 'out'), '--limit', 'judder_index_rad_s2=-1',
                     '-o', str(tmp_path / 'none')]) == 0    # no point inside: the legend alone
    (legend_only,) = (tmp_path / 'none').glob('*.png')
    assert region_pixels(png) > region_pixels(legend_only) + 20 * inside     # a ring per point inside
