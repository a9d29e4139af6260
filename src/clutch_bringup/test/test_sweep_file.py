"""Sweep files: axes, points and sampling, and every bad input as one line (file, axis,
problem) with exit 2 before any point runs. Nothing here runs a simulation."""
import subprocess
import textwrap

import numpy as np
import pytest

from clutch_bringup import scenario as scn
from clutch_bringup.sweep import axes, cli
from clutch_bringup.sweep.file import SweepError, load_sweep

from harness import executable


def sweep_file(tmp_path, body, name='s.yaml'):
    path = tmp_path / name
    path.write_text('sweep:\n  scenario: short_test\n' + textwrap.indent(textwrap.dedent(body), '  '))
    return path


def test_a_grid_is_every_combination_the_last_axis_fastest(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, '''
        axes:
          lining_state: {from: 0.0, to: 1.0, count: 3}
          engagement_time_s: [0.3, 0.5]
    '''))
    assert sweep.points == 6 and sweep.sampling == 'grid'
    assert sweep.point_values() == [{'lining_state': s, 'engagement_time_s': t}
                                    for s in (0.0, 0.5, 1.0) for t in (0.3, 0.5)]


@pytest.mark.parametrize('sampling', ['random', 'latin_hypercube'])
def test_samples_cover_the_ranges_and_repeat_for_the_same_seed(tmp_path, sampling):
    body = f'''
        axes:
          lining_state: {{from: 0.0, to: 1.0}}
          vehicle_mass_kg: [1500.0, 2500.0, 3500.0]
        sampling: {sampling}
        points: 30
        seed: 7
    '''
    points = load_sweep(sweep_file(tmp_path, body)).point_values()
    assert points == load_sweep(sweep_file(tmp_path, body, 'again.yaml')).point_values()
    states = np.array([p['lining_state'] for p in points])
    assert len(points) == 30 and np.all((states >= 0.0) & (states <= 1.0))
    assert {p['vehicle_mass_kg'] for p in points} == {1500.0, 2500.0, 3500.0}
    if sampling == 'latin_hypercube':     # one point in each of the 30 strata of the range
        assert sorted(np.floor(states * 30).astype(int)) == list(range(30))
    other_seed = load_sweep(sweep_file(tmp_path, body.replace('seed: 7', 'seed: 8'), 'b.yaml'))
    assert other_seed.point_values() != points and other_seed.fingerprint() != load_sweep(
        sweep_file(tmp_path, body, 'c.yaml')).fingerprint()


def test_a_point_is_the_base_scenario_with_the_named_changes():
    base = scn.load_scenario('engagement_new')
    config = axes.configure(base, {'lining_state': 0.25, 'engine_mean_torque_Nm': 300.0,
                                   'initial_temperature_C': 40.0, 'duration_s': 0.3,
                                   'engagement_time_s': 1.0, 'clamp_load_peak_N': 5000.0})
    arguments = config.simulate_arguments()
    assert arguments['lining'] == 'state:0.25' and config.thermal_lining == 'state:0.25'
    assert arguments['dynamics_overrides']['engine_mean_torque_Nm'] == 300.0
    assert arguments['thermal_overrides']['initial_temperature_C'] == 40.0
    loads = axes.clamp_loads(config)
    assert len(loads) == 300
    # Fig. 2 stretched to 1 s and scaled to 5 kN: at 0.25 s it is the original's 0.125 s, halved
    original = axes.profile_of(config.scenario)
    assert loads[250] == original.clamp_load(0.125) * 0.5


BAD = [
    ('axes: {lining_stat: [0, 1]}', 'lining_stat: unknown axis (did you mean lining_state'),
    ('axes: {lining_state: [0.0, 1.5]}', 'lining_state: 1.5 is outside the validated range [0, 1]'),
    ('axes: {lining_state: []}', 'lining_state: the axis has no values'),
    ('axes: {}', 'axes: must be a non-empty mapping'),
    ('axes: {initial_temperature_C: [30.0, 95.0]}', 'initial_temperature_C: initial_temperature_C 95.0 degC is '
     'outside the friction table temperatures [20, 90]'),
    ('axes: {clamp_load_peak_N: [5000, 15000]}', 'clamp_load_peak_N: clamp_load_peak_N 15000.0 N is outside '
     '(0, max_clamp_load_N = 12000 N]'),
    ('axes: {vehicle_mass_kg: [2000, -5]}', 'vehicle_mass_kg: must be > 0, got -5.0'),
    ('axes: {grade_rad: [0.0, 0.7]}', 'grade_rad: 0.7 is outside the validated range [-0.5, 0.5]'),
    ('axes: {duration_s: [0.1, -1]}', 'duration_s: must be in [1e-06'),
    ('axes: {profile: [gkinis2019_fig2, nosuch]}', "profile: no shipped profile 'nosuch'"),
    ('axes: {lining: [new, 0.5]}', 'lining: 0.5 is not a lining name'),
    ('axes: {lining_state: {from: 0, to: 1}}', 'lining_state: a range needs count for grid sampling'),
    ('axes: {lining_state: [0, 1]}\nsampling: sobol', 'sampling: must be one of grid, random, latin_hypercube'),
    ('axes: {lining_state: [0, 1]}\nsampling: random', 'points: random sampling needs the number of points'),
    ('axes: {lining_state: [0, 1]}\noutputs: [judder]', "outputs: unknown output 'judder'"),
    ('axes: {lining_state: [0, 1], lining: [new]}', 'lining_state: lining_state and lining both set the lining'),
    ('axes: {lining_state: [0, 1]}\nmap: {x: lining_state, y: grade_rad}', "map.y: 'grade_rad' is not an axis"),
    ('fixed: {clamp_load_peak_N: 8000}\naxes: {max_clamp_load_N: [5000.0, 12000.0]}',
     'max_clamp_load_N: clamp_load_peak_N 8000.0 N is outside (0, max_clamp_load_N = 5000 N]'),
    ('axes: {lining_state: [0, 1]}\ncolour: red', 'colour: unknown key'),
    ('axes: [\n', 'not valid YAML'),
]


@pytest.mark.parametrize('body, message', BAD, ids=[m.split(':')[0] for _, m in BAD])
def test_bad_input_is_one_line_naming_file_axis_and_problem_before_any_point_runs(tmp_path, capsys, body, message):
    path = sweep_file(tmp_path, body)
    with pytest.raises(SweepError) as error:
        load_sweep(path)
    assert str(error.value).startswith(f'{path}: ') and message in str(error.value)
    assert '\n' not in str(error.value)
    out = tmp_path / 'results'
    assert cli.main(['run', str(path), '-o', str(out), '--serial', '--no-progress']) == 2
    stderr = capsys.readouterr().err.strip().splitlines()
    assert stderr == [f'sweep: error: {error.value}']
    assert not out.exists()                                     # no point ran, nothing written


def test_the_installed_command_says_bad_input_in_one_line_and_helps(tmp_path):
    sweep = executable('clutch_bringup', 'sweep')
    path = sweep_file(tmp_path, 'axes: {lining_state: [0, 2]}')
    result = subprocess.run([str(sweep), 'run', str(path), '--serial'], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert result.stderr.strip() == (f'sweep: error: {path}: lining_state: 2 is outside the validated range '
                                     '[0, 1] (0 = new, 1 = worn)')
    shown = subprocess.run([str(sweep), 'run', '--help'], capture_output=True, text=True, timeout=120)
    assert shown.returncode == 0
    for text in ('--scheduler', '--resume', 'lining_state', 'latin_hypercube', 'judder_index_rad_s2',
                 'engagement_map'):
        assert text in shown.stdout
