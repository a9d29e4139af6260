"""The suite across two hosts made of network namespaces (netns_rig): how the test and the
benchmark start it, and what they read from its bags.

Host A runs the clamp-load source (the profile player) and a recorder of its own
(`recorder_a`); host B runs the suite (`run_suite --controller external`: dynamics,
thermal and recorder). Discovery is set from the environment only, as on a rig.
"""
import math
import re
import time
from pathlib import Path

import numpy as np

from clutch_bag.bag_reader import BagReader, MessageDecoder
from clutch_common import cdr
from harness import executable

PERIOD_MS = 1.0
RAMP_N_PER_S = 600.0        # realtime profile: a slow ramp, so every 1 ms command has its own value
SUBNET = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_STATIC_PEERS': ''}


def static_peers(*hosts):
    """The rig's discovery: no multicast, the other hosts named (ROS_STATIC_PEERS)."""
    return {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
            'ROS_STATIC_PEERS': ';'.join(host.address for host in hosts)}


def write_scenario(directory, name, **values):
    """A scenario whose clamp load comes from another host (controller: external)."""
    lines = ''.join(f'  {k}: {v}\n' for k, v in values.items())
    path = directory / f'{name}.yaml'
    path.write_text(f'scenario:\n  output_dir: {directory}\n  controller: external\n{lines}')
    return path


def write_ramp_profile(directory, duration_s=20.0):
    path = directory / 'ramp.csv'
    path.write_text(f'time [s],clamp_load [N]\n0,0\n{duration_s},{duration_s * RAMP_N_PER_S}\n')
    return path


def start_suite(processes, host, scenario_path, name, env):
    """Host B: run_suite (its bag is scenario_path's directory / name)."""
    return processes.spawn(f'run_suite-{name}', host.argv(
        executable('clutch_bringup', 'run_suite'), scenario_path, '--name', name), env=env)


def start_source(processes, host, bag, env, recorder_include='', **player):
    """Host A: the profile player (player: its parameters) and recorder_a recording to bag
    (recorder_include: its include_regex, '' = every topic; bag None: no recorder_a)."""
    recorder = None
    if bag is not None:
        only = ['-p', f'include_regex:={recorder_include}'] if recorder_include else []
        recorder = processes.spawn('recorder_a', host.argv(
            executable('clutch_bag', 'recorder'), '--ros-args', '-r', '__node:=recorder_a',
            '-p', f'output:={bag}', '-p', 'discovery_period_s:=0.1', *only), env=env)
    gate = 'dynamics_node,recorder' + (',recorder_a' if recorder else '')
    # on_end hold: host B's dynamics node ends the run, as in run_suite
    args = ['--ros-args', '-p', f'wait_for_subscriber:={gate}', '-p', 'on_end:=hold']
    for key, value in player.items():
        args += ['-p', f'{key}:={value}']
    player = processes.spawn('profile_player', host.argv(
        executable('clutch_driver_input', 'profile_player'), *args), env=env)
    return player, recorder


def wait_for_log(path, text, proc, timeout_s=60.0):
    """Wait until the log file at path (written by proc's children) holds text."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors='replace'):
            return
        assert proc.poll() is None, f'exited {proc.returncode} before {text!r} in {path}'
        time.sleep(0.02)
    raise AssertionError(f'{text!r} never came in {path}')


def wait_exit(processes, proc, timeout_s=120.0):
    """The exit code; a process still running after timeout_s is stopped and reported, with
    the logs of the suite's own processes (run_suite names their directory)."""
    try:
        return proc.wait(timeout_s)
    except Exception:
        processes.interrupt(proc)
        time.sleep(1.0)                 # the children's stack dumps reach their logs
        output = processes.output(proc)
        logs = re.search(r'logs in (\S+)', output)
        for log in sorted(Path(logs.group(1)).glob('*.log')) if logs else []:
            output += f'\n--- {log.name} (last 6000 characters):\n{log.read_text(errors="replace")[-6000:]}'
        raise AssertionError(f'did not end within {timeout_s} s:\n{output}')


def stop(processes, *procs):
    """Ctrl-C each; every one must exit 0. Their outputs."""
    outputs = []
    for proc in procs:
        code = processes.interrupt(proc)
        outputs.append(processes.output(proc))
        assert code == 0, outputs[-1]
    return outputs


def cut_link(host, seconds):
    """host's cable pulled for `seconds`; returns (cut, restored) [ns, system clock]: the
    moment the cut had been made, and the moment the re-plugging began (the link can carry
    messages a few ms before `ip` returns, and a suite answers within them)."""
    host.cut()
    cut = time.time_ns()
    time.sleep(seconds)
    restored = time.time_ns()
    host.restore()
    return cut, restored


def contacts(bag):
    """[(log time [ns], ContactReading)] of the bag's clutch_contact."""
    return [(m.log_time_ns, cdr.read_clutch_contact(m.data))
            for m in BagReader(bag, progress=False).messages({'/clutch_contact'})]


def commands(bag, source_id='profile_player'):
    """[(log time [ns], ClampLoadCommand)] of the bag's clamp_load from source_id."""
    out = []
    for m in BagReader(bag, progress=False).messages({'/clamp_load'}):
        command = cdr.read_clamp_load(m.data)
        if command.source_id == source_id:
            out.append((m.log_time_ns, command))
    return out


def last_dynamics_diagnostics(bag):
    """{key: value} of the dynamics node's last /diagnostics status in the bag."""
    decoder, values = MessageDecoder(), None
    for m in BagReader(bag, progress=False).messages({'/diagnostics'}):
        for status in decoder.decode(m).status:
            if status.name.lstrip('/').startswith('dynamics_node'):
                values = {kv.key: kv.value for kv in status.values}
    return values


def lateness_ms(received, start_ns=0, end_ns=math.inf):
    """Receive time minus stamp [ms] of the clutch_contact samples stamped in the span
    (without the initial state at t = 0); received: contacts(bag)."""
    stamps = [(log_ns, c.stamp_ns) for log_ns, c in received]
    return np.array([(log_ns - stamp) / 1e6 for log_ns, stamp in stamps[1:]
                     if start_ns <= stamp < end_ns])


def command_stamps(sent):
    """{clamp load [N]: stamp [ns] of the first command with it}; sent: commands(bag). A
    contact names its command by its clamp load (each command of the ramp has its own)."""
    stamp_of = {}
    for _, command in sent:
        stamp_of.setdefault(command.clamp_load, command.stamp_ns)
    return stamp_of


def command_latency_ms(received, sent, end_ns=math.inf):
    """Command stamp to receiving the clutch_contact that used it [ms], for contacts
    received before end_ns; received: contacts(bag), sent: commands(bag)."""
    stamp_of = command_stamps(sent)
    return np.array([(log_ns - stamp_of[c.field('clamp_load')]) / 1e6 for log_ns, c in received
                     if log_ns < end_ns and c.field('clamp_load') > 0
                     and c.field('clamp_load') in stamp_of])


def back_in_charge_s(received, sent, restored_ns, within_ms=5.0):
    """Seconds from restored_ns to the first period (stamp) that used a command stamped at
    most within_ms before it: the controller in charge again after an outage; None: never."""
    stamp_of = command_stamps(sent)
    for _, c in received:
        stamp = stamp_of.get(c.field('clamp_load'))
        if (c.stamp_ns > restored_ns and stamp is not None
                and 0 <= c.stamp_ns - stamp <= within_ms * 1e6):
            return (c.stamp_ns - restored_ns) / 1e9
    return None


def timing_summary(on_time_at, latency_at):
    """One line: periods on time (<= 1 period late) and command latency, per place."""
    parts = [f'on time at {where} {100 * np.mean(late <= PERIOD_MS):.2f} % of {len(late)}'
             for where, late in on_time_at.items()]
    parts += [f'command -> clutch_contact at {where}: p50 {np.percentile(lat, 50):.2f} ms, '
              f'p99 {np.percentile(lat, 99):.2f} ms, max {lat.max():.2f} ms'
              for where, lat in latency_at.items()]
    return '; '.join(parts)
