"""The node suite of one scenario as processes: start, watch, stop, finalize.

Start: recorder, thermal_node, the controller (profile player; or your own, controller:
external) and dynamics_node, all at once, like a launch file does: each as its own process,
or (composed: true) all in one composed_suite process. The dynamics node
itself holds t = 0 until the recorder has subscribed to its outputs and matched
(wait_for_subscribers: recorder) and its peers are there, so nothing is lost to a start
order. End: the dynamics node exits 0 at duration_s; then the others get SIGINT (the
profile player publishes its final message), the recorder last, which finalizes the bag.
Failure: any node that exits early or non-zero ends the run; the runner names it.
"""
import signal
import time
from datetime import datetime
from pathlib import Path

import yaml

from clutch_bringup import scenario as scn
from clutch_common import middleware
from clutch_common.entry import stop_request
from clutch_bringup.node_process import NodeProcess
from clutch_common.child_process import exit_description

#: topics of which a lockstep bag holds one message per period (+ the initial state)
PERIOD_TOPICS = ('/driveline_state', '/clutch_contact', '/clutch_temperatures')
SETTLE_S = 0.5              # after the dynamics node's exit: last answers reach the recorder
STOP_TIMEOUT_S = 10.0       # per node, SIGINT -> exit; then SIGKILL
RECORDER_STOP_TIMEOUT_S = 60.0
STALL_TIMEOUT_S = 20.0      # lockstep: no progress for this long is a failure


class SuiteFailure(RuntimeError):
    """The run failed; node names the node at fault ('' for the runner itself)."""

    def __init__(self, node, message):
        self.node = node
        super().__init__(message)


class IncompleteBag(SuiteFailure):
    """Every node finished, but the bag misses some of a lockstep run's messages."""


def run_names(s, name=None, now=None):
    """(bag directory, run-files directory) of a run: <output_dir>/<name>-<timestamp>."""
    stamp = (now or datetime.now()).strftime('%Y%m%d-%H%M%S')
    base = name or f'{scn.run_label(s)}-{stamp}'
    bag_dir = Path(s.output_dir) / base
    return bag_dir, Path(s.output_dir) / f'{base}.run'


def write_run_files(s, bag_dir, run_dir):
    """The run's files beside its bag: params.yaml (every node's parameters, keyed by node
    name in the scenario's namespace) and the resolved scenario.yaml; returns params.yaml."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=False)
    parameters = {node: params for (_, _, node), params in scn.node_parameters(s, bag_dir).items()}
    params_file = run_dir / 'params.yaml'
    params_file.write_text(scn.params_file_text(parameters, s.namespace))
    (run_dir / 'scenario.yaml').write_text(scn.scenario_text(s))
    return params_file


class Suite:
    """Runs scenario s once; see the module docstring. progress(text) shows a status line."""

    def __init__(self, s, bag_dir, run_dir, progress=print):
        self.s = s
        self.bag_dir, self.run_dir = Path(bag_dir), Path(run_dir)
        self.progress = progress
        self.nodes = {}
        self.monitor = None
        self.executor = None
        self.first_progress = None             # (wall [s], simulated [s]) of the first report
        self.last_sim_time_s, self.last_advance_wall = None, None
        self.ends_run = None                    # the process whose exit 0 ends the run
        self.foxglove_url = None                # where the bridge serves, once its log says

    # ---- set-up ---------------------------------------------------------------------
    def write_run_files(self):
        if self.bag_dir.exists():
            raise SuiteFailure('', f'{self.bag_dir} already exists; choose another --name')
        self.params_file = write_run_files(self.s, self.bag_dir, self.run_dir)

    def start_node(self, package, executable, extra_args=()):
        node = NodeProcess(executable, package, executable, self.params_file, self.run_dir,
                           extra_args, scn.ros_arguments(self.s))
        self.nodes[executable] = node
        return node

    def init_ros(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from clutch_bringup.suite_monitor import SuiteMonitor
        middleware.prepare()
        rclpy.init(args=['run_suite'], signal_handler_options=SignalHandlerOptions.NO)
        self.monitor = SuiteMonitor()
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.monitor)

    def spin(self, seconds=0.05):
        self.executor.spin_once(timeout_sec=seconds)

    @property
    def stop_requested(self):
        """The name of the signal (Ctrl-C / SIGTERM) that asked the run to stop, or None."""
        return stop_request().reason

    # ---- watching ---------------------------------------------------------------------
    def check_nodes(self, finished_ok=()):
        """Raise SuiteFailure for a node that has exited (unless it is in finished_ok with 0)."""
        for name, node in self.nodes.items():
            code = node.poll()
            if code is None or (name in finished_ok and code == 0):
                continue
            tail = '\n'.join(f'    {line}' for line in node.tail())
            raise SuiteFailure(name, f'{name} stopped unexpectedly ({exit_description(code)}); '
                                     f'log {node.log_path}:\n{tail}')

    def show_foxglove_url(self):
        """Say once where the Foxglove bridge serves (with foxglove_port 0, the port it got)."""
        if not self.s.foxglove or self.foxglove_url is not None:
            return
        from clutch_bag.foxglove_bridge import served_url
        bridge = self.nodes.get('foxglove_bridge') or self.nodes['composed_suite']
        self.foxglove_url = served_url(bridge.log_path.read_text(errors='replace'))
        if self.foxglove_url is not None:
            self.progress(f'run_suite: Foxglove bridge on {self.foxglove_url}')

    def show_progress(self):
        t = self.monitor.sim_time_s
        if t is None:
            return
        now = time.monotonic()
        if self.first_progress is None:
            self.first_progress = (now, t)
        wall0, t0 = self.first_progress
        rate = f', {(t - t0) / (now - wall0):.2f}x real time' if now > wall0 and t > t0 else ''
        self.progress(f'sim t = {t:.3f} / {self.s.duration_s:g} s '
                      f'({100 * t / self.s.duration_s:.0f} %){rate}')

    # ---- the run ----------------------------------------------------------------------
    def start(self):
        """Start every node (module doc); returns False if interrupted meanwhile."""
        names = [node for (_, _, node) in scn.node_parameters(self.s, self.bag_dir)]
        if self.s.controller != 'profile_player':
            self.progress('waiting for your controller: publish clutch_msgs/ClampLoad on '
                          f'clamp_load with source_id {self.s.controller_source_id!r}')
        if self.s.composed:
            self.ends_run = self.start_node('clutch_bringup', 'composed_suite',
                                            ['--nodes', ','.join(names)])
        else:
            for package, executable, _ in scn.node_parameters(self.s, self.bag_dir):
                self.start_node(package, executable)
            self.ends_run = self.nodes['dynamics_node']
        return not self.stop_requested

    def wait_for_end(self):
        """Until the dynamics node has finished (or Ctrl-C); returns True when it finished."""
        last_shown = 0.0
        while True:
            if self.stop_requested:
                return False
            if self.ends_run.poll() == 0:
                return True
            self.check_nodes()
            self.spin(0.1)
            if time.monotonic() - last_shown >= 1.0:
                self.show_foxglove_url()
                self.show_progress()
                last_shown = time.monotonic()
                self.check_stall()

    def check_stall(self):
        """lockstep: fail (naming the dynamics node's wait) when simulated time stops."""
        t = self.monitor.sim_time_s
        if self.s.time_mode != 'lockstep' or t is None:
            return
        if t != self.last_sim_time_s:
            self.last_sim_time_s, self.last_advance_wall = t, time.monotonic()
        elif time.monotonic() - self.last_advance_wall > STALL_TIMEOUT_S:
            raise SuiteFailure('dynamics_node', f'lockstep stalled at t = {t} s for '
                               f'{STALL_TIMEOUT_S:g} s: {self.monitor.dynamics_status}')

    def settle(self):
        deadline = time.monotonic() + SETTLE_S
        while time.monotonic() < deadline and not self.stop_requested:
            self.spin(0.05)

    def stop_all(self):
        """SIGINT every node, the recorder after the others have stopped (it records their
        last messages); returns {name: (code, killed)}."""
        results = {}
        others = {name: node for name, node in self.nodes.items() if name != 'recorder'}
        for node in others.values():
            node.signal(signal.SIGINT)
        for name, node in others.items():
            results[name] = node.wait_or_kill(RECORDER_STOP_TIMEOUT_S if self.s.composed
                                              else STOP_TIMEOUT_S)
        recorder = self.nodes.get('recorder')
        if recorder is not None:
            results['recorder'] = recorder.stop(RECORDER_STOP_TIMEOUT_S)
        for node in self.nodes.values():
            node.kill_group()
            node.close()
        return results

    def shutdown_ros(self):
        import rclpy
        if self.monitor is not None:
            self.monitor.destroy_node()
        rclpy.try_shutdown()
        middleware.remove_stale(exiting=True)   # what its nodes killed with -9 left

    def bag_counts(self):
        """{topic: message count} from the finalized bag's metadata.yaml ({} if the bag is
        not finalized: no metadata.yaml, or a file of a split bag it does not list yet)."""
        try:
            text = (self.bag_dir / 'metadata.yaml').read_text()
        except OSError:
            return {}
        info = yaml.safe_load(text)['rosbag2_bagfile_information']
        if {f.name for f in self.bag_dir.glob('*.mcap')} - set(info['relative_file_paths']):
            return {}
        return {t['topic_metadata']['name']: t['message_count']
                for t in info['topics_with_message_count']}

    def check_bag(self):
        """Lockstep: every period's sample must be in the bag; raise SuiteFailure if not."""
        counts = self.bag_counts()
        if not counts:
            raise SuiteFailure('recorder', f'the recorder left no finalized bag in {self.bag_dir}')
        if self.s.time_mode != 'lockstep':
            return counts
        expected = self.s.periods + 1
        ns = self.s.namespace
        period_topics = [ns + t for t in PERIOD_TOPICS]
        if not self.s.thermal_coupling:
            period_topics.remove(f'{ns}/clutch_temperatures')
        short = {t: counts.get(t, 0) for t in period_topics if counts.get(t, 0) < expected}
        clamp_load = f'{ns}/clamp_load'
        if self.s.controller == 'profile_player' and counts.get(clamp_load, 0) < self.s.periods:
            short[clamp_load] = counts.get(clamp_load, 0)
        if short:
            raise IncompleteBag('recorder', f'the bag misses messages: expected {expected} per '
                                            f'topic, got {short}')
        return counts
