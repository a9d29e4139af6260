"""The inspect CLI: parser, info/report/csv/plot/compare/recover on bags written here (split
into files, too), a bag written by rosbags itself, and broken inputs (clear error, no
traceback, no hang)."""
import csv
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from clutch_bag import schemas
from clutch_bag.bag_reader import BagReader, split_order
from clutch_bag.bag_writer import BagWriter
from clutch_bag.inspect_cli import build_parser, main

PERIOD_S = 1e-3
DURATION_S = 1.0
FIRST_LOCK_S, UNLOCK_S, FINAL_LOCK_S = 0.5, 0.52, 0.6
JUDDER_HZ = 12.0
NAMES = ['engine', 'flywheel', 'clutch_disc', 'gearbox']
TYPES = {'/driveline_state': 'clutch_msgs/msg/DrivelineState',
         '/clutch_contact': 'clutch_msgs/msg/ClutchContact',
         '/clutch_temperatures': 'clutch_msgs/msg/ClutchTemperatures'}


def typestore():
    store = get_typestore(Stores.EMPTY)
    for type_name in TYPES.values():
        types = get_types_from_msg(schemas.full_definition(type_name), type_name)
        store.register({k: v for k, v in types.items() if k not in store.fielddefs})
    return store


def header(store, t):
    sec = int(t)
    return store.types['std_msgs/msg/Header'](
        stamp=store.types['builtin_interfaces/msg/Time'](sec=sec, nanosec=round((t - sec) * 1e9)),
        frame_id='')


def state_at(t):
    if t < FIRST_LOCK_S:
        return 1                                   # SLIPPING_FORWARD
    if t < UNLOCK_S:
        return 2                                   # LOCKED
    return 1 if t < FINAL_LOCK_S else 2


def write_synthetic_bag(path, judder_amplitude, **writer_options):
    """A slip that decays to lock-up, with a 12 Hz oscillation of the disc acceleration
    (amplitude [rad/s²]) before the final lock-up, and temperatures rising linearly."""
    store = typestore()
    writer = BagWriter(path, **writer_options)
    ids = {topic: writer.add_topic(topic, type_name, schemas.full_definition(type_name))
           for topic, type_name in TYPES.items()}
    n = round(DURATION_S / PERIOD_S)
    for k in range(n + 1):
        t = k * PERIOD_S
        slipping = t < FINAL_LOCK_S
        # the mean acceleration decays smoothly to zero at lock-up; the oscillation is
        # phased to end at a zero crossing there
        accel = (300.0 * (1.0 - t / FINAL_LOCK_S) ** 2 + judder_amplitude
                 * math.sin(2 * math.pi * JUDDER_HZ * (t - FINAL_LOCK_S)) if slipping else 0.0)
        disc_speed = min(200.0, 20.0 + 300.0 * t)
        drive = store.types['clutch_msgs/msg/DrivelineState'](
            header=header(store, t), inertia_names=NAMES,
            angle=np.array([0.0, 200.0 * t, 100.0 * t * t, 50.0 * t]),
            angular_velocity=np.array([200.0, 200.0, disc_speed, disc_speed / 3]),
            angular_acceleration=np.array([0.0, 0.0, accel, accel / 3]),
            engine_torque=100.0, resistive_torque=10.0, vehicle_speed=5.0 * t)
        contact = store.types['clutch_msgs/msg/ClutchContact'](
            header=header(store, t), state=state_at(t), friction_torque=90.0,
            flywheel_speed=200.0, disc_speed=disc_speed, slip_speed=200.0 - disc_speed,
            sliding_speed=1.0, friction_coefficient=0.3, clamp_load=3000.0,
            lining_temperature=20.0, friction_power=1000.0, friction_work=1000.0 * t,
            lining='new')
        temps = store.types['clutch_msgs/msg/ClutchTemperatures'](
            header=header(store, t), disc_temperature=20.0 + 2.4 * t,
            flywheel_temperature=20.0 + 0.5 * t, pressure_plate_temperature=20.0 + 1.0 * t,
            heat_generated=1000.0 * t, heat_stored=900.0 * t, heat_convected=60.0 * t,
            heat_conducted_out=40.0 * t, lining='new')
        log_ns = 1_700_000_000_000_000_000 + k * 1_000_000
        for topic, msg in (('/driveline_state', drive), ('/clutch_contact', contact),
                           ('/clutch_temperatures', temps)):
            writer.write(ids[topic], store.serialize_cdr(msg, TYPES[topic]), log_ns)
    writer.close()
    return path


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('inspect')
    return (write_synthetic_bag(tmp / 'judder', judder_amplitude=40.0),
            write_synthetic_bag(tmp / 'smooth', judder_amplitude=0.0))


@pytest.fixture(scope='module')
def split_bag(tmp_path_factory):
    """The judder bag split into files of 64 KiB."""
    return write_synthetic_bag(tmp_path_factory.mktemp('inspect_split') / 'judder', 40.0,
                               chunk_size_bytes=16384, max_bag_size_bytes=65536)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def report_of(capsys, bag):
    import json
    code, out, _ = run(capsys, 'report', bag, '--json', '--no-progress')
    assert code == 0
    return json.loads(out)


def test_inspect_info_loads_no_plotting_or_signal_library():
    """`inspect info` (and the parser of every verb) starts without matplotlib and
    scipy.signal, which took 1.4 s of its 1.8 s start: they load when a verb draws or filters."""
    probe = ('import sys; from clutch_bag.inspect_cli import build_parser; build_parser(); '
             "print(sorted(m for m in sys.modules if m.startswith(('matplotlib', 'scipy.signal'))))")
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == '[]', result.stdout


def test_parser_verbs_and_error_paths(tmp_path, capsys):
    parser = build_parser()
    args = parser.parse_args(['csv', str(tmp_path), '--topic', 't', '--fields', 'a[2],b.c'])
    assert [f.text for f in args.fields] == ['a[2]', 'b.c']
    for bad in (['info', str(tmp_path / 'missing')],
                ['csv', str(tmp_path), '--topic', 't', '--fields', 'a[2'],
                ['recover', str(tmp_path), '-o', str(tmp_path)],
                ['nosuchverb'], []):
        with pytest.raises(SystemExit) as exit_info:
            parser.parse_args(bad)
        assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert 'no such bag' in err and 'not a field path' in err and 'already exists' in err


def test_report_numbers_match_what_was_written(bags, capsys):
    report = report_of(capsys, bags[0])
    assert report['lockup_times_s'] == pytest.approx([FIRST_LOCK_S, FINAL_LOCK_S], abs=1e-9)
    assert report['final_lockup_s'] == pytest.approx(FINAL_LOCK_S, abs=1e-9)
    assert report['stick_slip_transitions'] == 3
    assert report['peak_disc_temperature_C'] == pytest.approx(22.4)
    assert report['final_flywheel_temperature_C'] == pytest.approx(20.5)
    assert report['peak_pressure_plate_temperature_C'] == pytest.approx(21.0)
    assert report['friction_work_J'] == pytest.approx(1000.0)
    assert report['heat_generated_J'] == pytest.approx(1000.0)
    assert report['energy_balance_residual_J'] == pytest.approx(0.0, abs=1e-9)
    assert report['final_vehicle_speed_m_s'] == pytest.approx(5.0)
    # a 40 rad/s² sine in the band has RMS 40/sqrt(2) ≈ 28.3 (filter edge effects aside)
    assert report['judder_index_rad_s2'] == pytest.approx(40.0 / math.sqrt(2), rel=0.2)
    smooth = report_of(capsys, bags[1])
    assert smooth['judder_index_rad_s2'] < 0.05 * report['judder_index_rad_s2']


def test_info_lists_topics_counts_and_rates(bags, capsys):
    code, out, err = run(capsys, 'info', bags[0], '--no-progress')
    assert code == 0
    assert 'Messages:          3003' in out
    assert ('Topic: /clutch_contact | Type: clutch_msgs/msg/ClutchContact | Count: 1001 | '
            'Rate: 1000.0 Hz') in out
    assert 'Duration:          1.000000000s' in out
    assert 'warning' not in err


def test_csv_exports_chosen_fields(bags, capsys, tmp_path):
    out_file = tmp_path / 'disc.csv'
    code, _, err = run(capsys, 'csv', bags[0], '--topic', 'driveline_state', '--fields',
                       'angular_velocity[2],angular_velocity[clutch_disc],vehicle_speed',
                       '-o', out_file, '--no-progress')
    assert code == 0 and '1001 rows' in err
    rows = list(csv.reader(out_file.open()))
    assert rows[0] == ['time_s', 'angular_velocity[2]', 'angular_velocity[clutch_disc]',
                       'vehicle_speed']
    t, w2, wdisc, v = map(float, rows[101])
    assert t == pytest.approx(0.1) and w2 == wdisc == pytest.approx(50.0)
    assert v == pytest.approx(0.5)
    code, _, err = run(capsys, 'csv', bags[0], '--topic', 'driveline_state', '--fields',
                       'no_such_field', '--no-progress')
    assert code == 2 and "no field 'no_such_field'" in err


def test_plot_and_compare_write_pngs(bags, capsys, tmp_path):
    code, out, _ = run(capsys, 'plot', bags[0], '-o', tmp_path, '--no-progress')
    assert code == 0
    for line in out.split():
        assert Path(line).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    code, out, _ = run(capsys, 'compare', bags[0], bags[1], '-o', tmp_path / 'cmp',
                       '--no-progress')
    assert code == 0
    assert 'judder' in out and 'smooth' in out and 'judder_index_rad_s2' in out
    assert len(list((tmp_path / 'cmp').glob('*.png'))) == 2


def test_a_split_bag_inspects_as_the_unsplit_one(bags, split_bag, capsys, tmp_path):
    files = sorted(split_bag.glob('*.mcap'))
    assert len(files) >= 5
    assert report_of(capsys, split_bag) == report_of(capsys, bags[0])
    outputs = []
    for bag in (bags[0], split_bag):
        code, out, err = run(capsys, 'info', bag, '--no-progress')
        assert code == 0 and not err
        outputs.append(out.splitlines())
        code, _, _ = run(capsys, 'csv', bag, '--topic', 'clutch_contact', '--fields',
                         'state,friction_work', '-o', tmp_path / f'{bag.parent.name}.csv',
                         '--no-progress')
        assert code == 0
    assert outputs[1][:len(files)] == [f'{"Files:" if k == 0 else "":<19}{path}'
                                      for k, path in enumerate(sorted(files, key=split_order))]
    after_files = [line for line in outputs[1][len(files):] if not line.startswith('Bag size')]
    assert after_files == [line for line in outputs[0][1:] if not line.startswith('Bag size')]
    assert (tmp_path / f'{bags[0].parent.name}.csv').read_text() == \
        (tmp_path / f'{split_bag.parent.name}.csv').read_text()


def test_recover_keeps_the_closed_files_and_rebuilds_the_one_cut_short(split_bag, capsys, tmp_path):
    """What a recorder killed while writing its sixth file leaves: five finalized files that
    metadata.yaml lists, the sixth cut short (no summary, no footer, half a chunk)."""
    import yaml
    killed = tmp_path / 'killed'
    shutil.copytree(split_bag, killed)
    info = yaml.safe_load((killed / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    names = info['relative_file_paths']
    for name in names[6:]:
        (killed / name).unlink()
    cut = killed / names[5]
    cut.write_bytes(cut.read_bytes()[:cut.stat().st_size * 2 // 3])
    info['relative_file_paths'], info['files'] = names[:5], info['files'][:5]
    (killed / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}))
    code, out, err = run(capsys, 'recover', killed, '--no-progress')
    assert code == 0 and 'in 6 files into' in out, out
    assert f'in {names[5]}' in err and names[4] not in err, err      # the cut file only
    recovered = tmp_path / 'killed_recovered'
    original = [(m.file_index, m.channel.topic, m.data, m.log_time_ns)
                for m in BagReader(split_bag, progress=False).messages()]
    again = [(m.file_index, m.channel.topic, m.data, m.log_time_ns)
             for m in BagReader(recovered, progress=False).messages()]
    closed = [m for m in original if m[0] < 5]
    assert again[:len(closed)] == closed                              # file by file
    assert len(closed) < len(again) < len(closed) + info['files'][0]['message_count']
    assert again[len(closed):] == original[len(closed):len(again)]
    assert {m[0] for m in again} == set(range(6))
    assert sorted(p.name for p in recovered.glob('*.mcap')) == \
        sorted(f'killed_recovered_{k}.mcap' for k in range(6))


def test_bag_written_by_rosbags_is_readable(tmp_path, capsys):
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = typestore()
    bag = tmp_path / 'by_rosbags'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/clutch_contact', TYPES['/clutch_contact'],
                                           typestore=store)
        for k, state in enumerate([1, 1, 2, 3, 2]):
            msg = store.types[TYPES['/clutch_contact']](
                header=header(store, 0.1 * k), state=state, friction_torque=1.0,
                flywheel_speed=1.0, disc_speed=1.0, slip_speed=0.0, sliding_speed=0.0,
                friction_coefficient=0.3, clamp_load=1.0, lining_temperature=20.0,
                friction_power=0.0, friction_work=2.0 * k, lining='worn')
            writer.write(connection, 1000 + k, store.serialize_cdr(msg, TYPES['/clutch_contact']))
    report = report_of(capsys, bag)
    assert report['stick_slip_transitions'] == 3
    assert report['lockup_times_s'] == pytest.approx([0.2, 0.4])
    assert report['friction_work_J'] == pytest.approx(8.0)
    code, out, _ = run(capsys, 'info', bag, '--no-progress')
    assert code == 0 and 'Count: 5' in out


def inspect_subprocess(*argv):
    """Run the installed CLI (time-bounded): returns (exit code, stderr)."""
    from harness import executable
    proc = subprocess.run([str(executable('clutch_bag', 'inspect')), *map(str, argv)],
                          capture_output=True, text=True, timeout=60)
    return proc.returncode, proc.stderr


def test_broken_inputs_give_one_line_errors(tmp_path):
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    not_a_bag = tmp_path / 'notes.mcap'
    not_a_bag.write_text('hello\n')
    empty_dir = tmp_path / 'empty_dir'
    empty_dir.mkdir()
    for path, message in ((empty, 'empty file'), (not_a_bag, 'not an MCAP file'),
                          (empty_dir, 'not a bag')):
        code, err = inspect_subprocess('info', path)
        assert code == 2, err
        assert message in err and 'Traceback' not in err and len(err.splitlines()) == 1


def test_truncated_and_bit_flipped_bags_read_best_effort(bags, tmp_path):
    mcap = next(bags[0].glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    truncated = tmp_path / 'truncated.mcap'
    truncated.write_bytes(data[:len(data) // 2])
    code, err = inspect_subprocess('report', truncated, '--no-progress')
    assert code == 0 and 'stopped early' in err and 'Traceback' not in err
    flipped = tmp_path / 'flipped.mcap'
    for offset in range(len(data) // 3, len(data) // 3 + 64):
        data[offset] ^= 0xFF
    flipped.write_bytes(data)
    code, err = inspect_subprocess('info', flipped, '--no-progress')
    assert code == 0 and 'Traceback' not in err
    assert 'warning: ' in err and ('skipped' in err or 'stopped early' in err)
