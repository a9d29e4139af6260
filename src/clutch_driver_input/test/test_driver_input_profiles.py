"""Profiles of clutch_driver_input: shipped data, interpolation, purity, every malformed file."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from clutch_driver_input import validation
from clutch_driver_input.pedal_curve import DEFAULT_PEDAL_CURVE, shipped_pedal_curve
from clutch_driver_input.profile_reader import load_pedal_curve
from clutch_driver_input.profiles import ProfileError, find_profile, load_profile, shipped, shipped_names

SHIPPED = ['clamp_load_dip', 'gkinis2019_fig2', 'gkinis2019_fig8_consecutive', 'hurried_takeoff', 'slow_takeoff']
TABLE_A1_LOADS_N = [400, 900, 2250, 3750, 5000, 7000, 10000]


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return path


# --- shipped profiles -------------------------------------------------------------------

def test_every_shipped_profile_loads_and_stays_in_range():
    assert shipped_names() == SHIPPED
    for name in SHIPPED:
        profile = load_profile(shipped(name))
        t = np.linspace(-1.0, profile.duration + 1.0, 2001)
        load = profile.clamp_load_at(t)
        assert np.all(np.isfinite(load)) and load.min() >= 0.0 and load.max() <= 10000.0, name


def test_fig2_reconstruction_passes_through_table_a1_spread_evenly_over_half_a_second():
    profile = load_profile(shipped('gkinis2019_fig2'))
    t_i = np.arange(7) * 0.5 / 6
    np.testing.assert_allclose(profile.clamp_load_at(t_i), TABLE_A1_LOADS_N)
    assert profile.clamp_load(0.75) == 10000.0 and profile.duration == 1.0
    assert math.isnan(profile.pedal_position(0.2))


def test_interpolation_is_linear_between_samples_and_holds_outside():
    profile = load_profile(shipped('gkinis2019_fig2'))
    assert profile.clamp_load(5 / 24) == pytest.approx((3750 + 2250) / 2)   # half-way 1/6 s .. 1/4 s
    assert profile.clamp_load(0.125) == pytest.approx((900 + 2250) / 2)     # half-way 1/12 s .. 1/6 s
    assert profile.clamp_load(-5.0) == 400.0          # before the first sample: first value
    assert profile.clamp_load(99.0) == 10000.0        # after the end: last value


def test_fig8_series_cycles_engage_hold_release_dwell_with_the_brake_on_between():
    profile = load_profile(shipped('gkinis2019_fig8_consecutive'))
    assert profile.duration == pytest.approx(80.0)
    single = load_profile(shipped('gkinis2019_fig2'))
    t = np.linspace(0.0, 1.0, 101)
    for k in (0, 1, 19):   # every engagement equals the single one
        np.testing.assert_allclose(profile.clamp_load_at(k * 4.0 + t), single.clamp_load_at(t), atol=1e-6)
    assert profile.clamp_load(1.05) == pytest.approx(5000.0)                   # half-way through release
    assert profile.clamp_load(1.5) == 0.0 and profile.clamp_load(3.99999) == 0.0   # dwell: open
    assert profile.clamp_load(4.0) == 400.0                                    # step into the next engagement
    assert profile.clamp_load(80.5) == 0.0                                     # open after the series
    # the driver: take-off throttle not commanded while engaged, closed throttle and the
    # brake from the start of the release to the end of the dwell, as steps
    assert profile.driver_inputs(0.5) == (None, 0.0) and profile.driver_inputs(4.2) == (None, 0.0)
    assert profile.driver_inputs(1.0) == (-40.0, 3000.0) and profile.driver_inputs(3.5) == (-40.0, 3000.0)
    demand, brake = profile.driver_inputs_at(np.array([0.99, 1.0, 2.0, 4.0]))
    assert np.isnan(demand[[0, 3]]).all() and demand[1:3].tolist() == [-40.0, -40.0]
    assert brake.tolist() == [0.0, 3000.0, 3000.0, 0.0]


def test_driver_channels_in_a_csv_profile(tmp_path):
    path = write(tmp_path, 'd.csv', 'time [s],clamp_load [N],brake_torque [N m],engine_torque_demand [N m]\n'
                 '0,0,100,nan_is_not_allowed\n')
    with pytest.raises(ProfileError, match='is not a number'):
        load_profile(path)
    path = write(tmp_path, 'd.csv', 'time [s],clamp_load [N],brake_torque [N m]\n0,0,100\n1,10,300\n')
    profile = load_profile(path)
    assert profile.driver_inputs(0.5) == (None, 200.0)
    bad = write(tmp_path, 'e.csv', 'time [s],clamp_load [N],brake_torque [N m]\n0,0,-1\n')
    with pytest.raises(ProfileError, match='negative brake torque'):
        load_profile(bad)


def test_pedal_profiles_map_through_the_pedal_curve():
    profile = load_profile(shipped('hurried_takeoff'))
    curve = load_pedal_curve(shipped_pedal_curve(DEFAULT_PEDAL_CURVE))
    assert profile.pedal_position(0.175) == pytest.approx(0.5)
    assert profile.clamp_load(0.175) == pytest.approx(float(curve.clamp_load_at(0.5)))
    assert profile.clamp_load(0.0) == 0.0 and profile.clamp_load(0.5) == 10000.0
    assert curve.clamp_load_at(0.0) == 10000.0 and curve.clamp_load_at(1.0) == 0.0


def test_clamp_load_dip_falls_below_fig2_during_slip_only():
    dip, fig2 = load_profile(shipped('clamp_load_dip')), load_profile(shipped('gkinis2019_fig2'))
    assert dip.clamp_load(0.29) == 2250.0 < fig2.clamp_load(0.29)
    t = np.r_[np.linspace(0, 0.25, 20), np.linspace(1 / 3, 1.0, 20)]
    np.testing.assert_allclose(dip.clamp_load_at(t), fig2.clamp_load_at(t))


def test_value_is_a_pure_function_of_profile_and_time():
    profile = load_profile(shipped('slow_takeoff'))
    t = np.random.default_rng(1).uniform(-1.0, 4.0, 500)
    first = profile.clamp_load_at(t)
    profile.clamp_load_at(t[::-1])                     # any call order
    np.testing.assert_array_equal(profile.clamp_load_at(t), first)
    assert [profile.clamp_load(x) for x in t[:50]] == list(first[:50])     # scalar == vector
    np.testing.assert_array_equal(load_profile(shipped('slow_takeoff')).clamp_load_at(t), first)
    with pytest.raises(ValueError):
        profile.times_s[0] = 1.0                       # immutable


def test_previous_interpolation_and_steps(tmp_path):
    path = write(tmp_path, 'p.yaml', 'interpolation: previous\ncolumns: [\'time [s]\', \'clamp_load [N]\']\n'
                 'samples:\n  - [0, 100]\n  - [1, 200]\n  - [1, 300]\n  - [2, 400]\n')
    profile = load_profile(path)
    np.testing.assert_array_equal(profile.clamp_load_at(np.array([0.5, 0.999, 1.0, 1.5, 2.0, 3.0])),
                                  [100, 100, 300, 300, 400, 400])
    linear = load_profile(write(tmp_path, 'l.csv', 'time [s],clamp_load [N]\n0,100\n1,200\n1,300\n2,400\n'))
    np.testing.assert_allclose(linear.clamp_load_at(np.array([0.5, 1.0, 1.5])), [150, 300, 350])


def test_find_profile_takes_a_shipped_name_or_a_path(tmp_path):
    assert find_profile('gkinis2019_fig2') == shipped('gkinis2019_fig2')
    path = write(tmp_path, 'x.csv', 'time [s],clamp_load [N]\n0,1\n')
    assert find_profile(str(path)) == path
    with pytest.raises(ProfileError, match='no shipped profile of that name'):
        find_profile('no_such_profile')


# --- malformed files: one ProfileError naming file and line -----------------------------

MALFORMED = {
    'missing column': ('a.csv', 'time [s]\n0\n', 1, 'wrong columns'),
    'unknown column': ('a.csv', 'time [s],load [N]\n0,1\n', 1, "unknown column 'load'"),
    'wrong unit': ('a.csv', 'time [s],clamp_load [kN]\n0,1\n', 1, r"unknown unit \[kN\]; expected 'clamp_load \[N\]'"),
    'missing unit': ('a.csv', 'time,clamp_load [N]\n0,1\n', 1, "no unit; expected 'time \\[s\\]'"),
    'time decreases': ('a.csv', 'time [s],clamp_load [N]\n0,1\n0.5,2\n0.4,3\n', 4, 'must not decrease'),
    'three at one time': ('a.csv', 'time [s],clamp_load [N]\n0,1\n0,2\n0,3\n', 4, 'three samples'),
    'negative time': ('a.csv', 'time [s],clamp_load [N]\n-1,1\n', 2, 'negative'),
    'nan': ('a.csv', 'time [s],clamp_load [N]\n0,1\n# c\n1,nan\n', 4, 'must be finite'),
    'inf': ('a.csv', 'time [s],clamp_load [N]\n0,inf\n', 2, 'must be finite'),
    'not a number': ('a.csv', 'time [s],clamp_load [N]\n0,1\n1,ten\n', 3, "'ten' is not a number"),
    'too many values': ('a.csv', 'time [s],clamp_load [N]\n0,1,2\n', 2, 'expected 2 values'),
    'negative load': ('a.csv', 'time [s],clamp_load [N]\n0,1\n1,-5\n', 3, 'negative clamp load'),
    'absurd load': ('a.csv', 'time [s],clamp_load [N]\n0,1e9\n', 2, 'sanity limit'),
    'pedal above 1': ('a.csv', 'time [s],pedal_position [1]\n0,0.5\n1,1.2\n', 3, r'outside \[0, 1\]'),
    'pedal below 0': ('a.csv', 'time [s],pedal_position [1]\n0,-0.1\n', 2, r'outside \[0, 1\]'),
    'empty': ('a.csv', '', 1, 'empty file'),
    'only comments': ('a.csv', '# nothing\n\n', 1, 'empty file'),
    'header only': ('a.csv', 'time [s],clamp_load [N]\n', 1, 'no samples'),
    'not utf-8': ('a.csv', b'time [s],clamp_load [N]\n0,\xff\n', 2, 'not UTF-8'),
    'yaml syntax': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]\n', 3, 'YAML syntax'),
    'yaml unknown key': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\nrepaet: {}\n', 3, "unknown key 'repaet'"),
    'yaml wrong unit': ('a.yaml', 'columns: [\'time [ms]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\n', 1, r"expected 'time \[s\]'"),
    'yaml bad sample': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples:\n  - [0, 1]\n  - [1]\n', 4, 'a sample is a list of 2'),
    'yaml negative load': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples:\n  - [0, 1]\n  - [1, -1]\n', 4, 'negative clamp load'),
    'yaml not a mapping': ('a.yaml', '- 1\n- 2\n', 1, 'must be a mapping'),
    'yaml empty': ('a.yaml', '', 1, 'empty file'),
    'yaml no samples': ('a.yaml', 'description: x\n', 1, 'needs samples_file'),
    'yaml bad interpolation': ('a.yaml', 'interpolation: cubic\ncolumns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\n', 1, "interpolation 'cubic'"),
    'yaml repeat count': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\nrepeat:\n  count: two\n  release [s]: 1\n  dwell [s]: 1\n', 4, 'not a whole number'),
    'yaml repeat dwell': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\nrepeat:\n  count: 2\n  release [s]: 1\n  dwell [s]: 0\n', 4, 'dwell'),
    'yaml repeat not at 0': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples:\n  - [1, 1]\nrepeat:\n  count: 2\n  release [s]: 1\n  dwell [s]: 1\n', 3, 'must start at time 0'),
    'yaml pedal curve on load': ('a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\npedal_curve: diaphragm_spring_10kN\n', 3, 'only to pedal_position'),
    'yaml unknown pedal curve': ('a.yaml', 'columns: [\'time [s]\', \'pedal_position [1]\']\nsamples: [[0, 1]]\npedal_curve: nope\n', 3, "no shipped pedal curve 'nope'"),
    'yaml nested deep': ('a.yaml', '[' * 5000, 1, 'YAML'),
}


@pytest.mark.parametrize('case', sorted(MALFORMED))
def test_malformed_file_gives_one_error_naming_file_and_line(tmp_path, case):
    name, text, line, problem = MALFORMED[case]
    path = write(tmp_path, name, text)
    with pytest.raises(ProfileError, match=problem) as error:
        load_profile(path)
    assert error.value.path == str(path) and error.value.line == line
    assert str(error.value).startswith(f'{path}:{line}: ')


def test_error_in_a_referenced_csv_names_that_file(tmp_path):
    csv = write(tmp_path, 'base.csv', 'time [s],clamp_load [N]\n0,1\n1,-2\n')
    with pytest.raises(ProfileError, match=f'^{csv}:3: negative clamp load'):
        load_profile(write(tmp_path, 'a.yaml', 'samples_file: base.csv\n'))


def test_unknown_format_and_missing_file(tmp_path):
    with pytest.raises(ProfileError, match="unknown profile format '.txt'"):
        load_profile(write(tmp_path, 'a.txt', 'time [s],clamp_load [N]\n0,1\n'))
    with pytest.raises(ProfileError, match='cannot read the file'):
        load_profile(tmp_path / 'missing.csv')


def test_huge_file_is_rejected_at_the_size_limit(tmp_path):
    row = '0.5,100\n'
    path = write(tmp_path, 'huge.csv', 'time [s],clamp_load [N]\n' + row * (validation.MAX_CSV_BYTES // len(row) + 1))
    with pytest.raises(ProfileError, match='size limit of 16777216 bytes') as error:
        load_profile(path)
    assert error.value.line == path.read_bytes()[:validation.MAX_CSV_BYTES].count(b'\n') + 1


def test_sample_and_repeat_limits(tmp_path, monkeypatch):
    from clutch_driver_input import profile_reader, repeat
    monkeypatch.setattr(profile_reader, 'MAX_SAMPLES', 3)
    with pytest.raises(ProfileError, match='more than 3 samples') as error:
        load_profile(write(tmp_path, 'a.csv', 'time [s],clamp_load [N]\n0,1\n1,1\n2,1\n3,1\n'))
    assert error.value.line == 5
    monkeypatch.setattr(repeat, 'MAX_SAMPLES', 10)
    with pytest.raises(ProfileError, match='exceed the limit of 10 samples') as error:
        load_profile(write(tmp_path, 'a.yaml', 'columns: [\'time [s]\', \'clamp_load [N]\']\nsamples: [[0, 1]]\n'
                           'repeat:\n  count: 5\n  release [s]: 1\n  dwell [s]: 1\n'))
    assert error.value.line == 4


# --- fuzz: anything ⇒ a Profile or a ProfileError, never another exception -----------------

VALID_CSV = shipped('gkinis2019_fig2').read_bytes()
VALID_YAML = b'columns: [\'time [s]\', \'pedal_position [1]\']\nsamples:\n  - [0, 1]\n  - [0.5, 0]\nrepeat:\n  count: 3\n  release [s]: 0.1\n  dwell [s]: 0.2\n'
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _load_or_profile_error(path):
    try:
        profile = load_profile(path)
    except ProfileError as error:
        assert str(error).startswith(str(path))
        return
    assert np.all(np.isfinite(profile.clamp_load_at(np.linspace(-1, profile.duration + 1, 50))))


@FUZZ
@given(data=st.binary(max_size=400), suffix=st.sampled_from(['.csv', '.yaml']))
def test_fuzz_random_bytes(tmp_path, data, suffix):
    _load_or_profile_error(write(tmp_path, 'f' + suffix, data))


@FUZZ
@given(cut=st.integers(0, len(VALID_CSV)), which=st.sampled_from(['csv', 'yaml']))
def test_fuzz_truncated_files(tmp_path, cut, which):
    data = VALID_CSV if which == 'csv' else VALID_YAML
    _load_or_profile_error(write(tmp_path, 'f.' + which, data[:cut * len(data) // len(VALID_CSV)]))


_yaml_values = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=8),
                            lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3),
                            max_leaves=12)


@FUZZ
@given(columns=_yaml_values, samples=_yaml_values, repeat=_yaml_values,
       extra=st.sampled_from(['', 'interpolation: previous\n', 'pedal_curve: diaphragm_spring_10kN\n', 'samples_file: 3\n']))
def test_fuzz_wrong_types_in_yaml(tmp_path, columns, samples, repeat, extra):
    import yaml
    text = yaml.safe_dump({'columns': columns, 'samples': samples, 'repeat': repeat}) + extra
    _load_or_profile_error(write(tmp_path, 'f.yaml', text))


@settings(max_examples=50, deadline=None)
@given(st.sampled_from(shipped_names()), st.lists(st.floats(-1.0, 60.0), min_size=1, max_size=50))
def test_the_players_scalar_value_is_the_array_value_bit_for_bit(name, times):
    """The profile player evaluates one time per period (Profile.clamp_load); the offline
    simulation evaluates arrays (clamp_load_at): lockstep equality needs the same bits."""
    profile = load_profile(shipped(name))
    times = times + profile.times_s.tolist()
    assert [profile.clamp_load(t) for t in times] == profile.clamp_load_at(np.array(times)).tolist()
    pedal = [profile.pedal_position(t) for t in times]
    assert np.array_equal(pedal, profile.pedal_position_at(np.array(times)), equal_nan=True)
