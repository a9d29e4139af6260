"""The one main() of every node of the suite, and of the composed suite.

    def main(args=None):
        return run_nodes([ThermalNode], args, prog='thermal_node', description=__doc__)

What every node gets from it:
- ``--help`` from the node classes' parameter tables (``PARAMETERS``) and exit 0;
- rclpy initialised without rclpy's own signal handlers: SIGINT and SIGTERM, any number of
  times and at any moment (a terminal's Ctrl-C reaches the whole process group, and
  ``ros2 launch`` adds its own SIGINT), only set a flag. The spin loop sees it within
  MAX_WAIT_S, every node finishes what it was doing (`SuiteNode.finish`), and the process
  exits 0. Nothing ever raises KeyboardInterrupt inside a callback or inside rclpy's C++;
- in-process delivery between the nodes of the process (clutch_common.local_delivery) for
  the per-period topics (`SuiteNode.create_suite_publisher` / `create_suite_subscription`):
  a message published by one node reaches the others of the process as its bytes, without
  DDS, and goes over DDS only when a subscriber outside the process has matched;
- one EventsExecutor for all nodes of the process, for what comes over DDS (other
  processes' messages, services, timers, the graph); the spin loop waits in it
  (`spin_once`: one event, or the timeout) until the next absolute steady-clock deadline a
  node asks for (`SuiteNode.deadline_ns`; a period tick never accumulates drift and never
  waits behind a timer queue) or the next housekeeping task. A deadline's messages and their
  answers (a period's contact, the temperatures it is answered with, the recorder's copies)
  are served in the same wake-up: one wake-up per deadline, not one per message. Local
  messages that keep coming (lockstep, where every answer makes the next period computable)
  are served in slices of LOCAL_SLICE_NS, with DDS events, signals and housekeeping between;
- housekeeping (diagnostics, a bag flush, graph polling: `SuiteNode.create_housekeeping`)
  and the garbage collector run in the slack between deadlines, never in the last
  HOUSEKEEPING_SLACK_NS before the next, so half a millisecond of diagnostics does not make
  a 1 kHz period late (a task is run anyway once it is a whole period of its own overdue).
  A task due less than TASK_WAIT_NS before a deadline waits for that deadline's wake-up
  and runs after the deadline's work: no wake-up of its own, and a task that could not
  run (too close to the deadline) is never waited for in a loop of empty waits;
- the middleware set up before rclpy.init (clutch_common.middleware: the suite's Fast DDS
  profile named, what dead processes left in /dev/shm removed, at the start and at the
  exit);
- exit codes: 0 done or stopped, 1 a node failed (named on stderr, with the traceback of
  the bug), 2 the node cannot start with these parameters (one line, no traceback).
The process ends when any node is done (the dynamics node at duration_s) or on a signal.
"""
import argparse
import gc
import os
import sys
import threading
import time
import traceback
import weakref

import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from clutch_common import middleware
from clutch_common.entry import stop_request
from clutch_common.local_delivery import LocalDelivery
from clutch_common.parameters import StartupError
from clutch_common.qos import compatible
from clutch_common.stamps import NS_PER_S

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
MAX_WAIT_S = 0.1            # the loop looks at the stop flag at least this often [s]
HOUSEKEEPING_SLACK_NS = 400_000   # housekeeping starts only this long or more before a deadline
LOCAL_SLICE_NS = 2_000_000  # local messages are served in slices of this long at most [ns]
COALESCE_NS = 100_000       # deadlines this close after the earliest share its wake-up [ns]
TASK_WAIT_NS = 2_000_000    # a task due this long or less before a deadline runs in its wake-up [ns]
GC_YOUNG_PERIOD_NS = 100_000_000  # collect the young generations this often [ns]
GC_FULL_PERIOD_NS = 10_000_000_000   # and everything (what the run made) this often [ns]
DRAIN_S = 0.3               # after the producers finished: their last messages reach the recorder [s]
EXIT_GRACE_S = 5.0          # then destroying the nodes and rclpy may take this long, no longer [s]


class Housekeeping:
    """A periodic task of a node that can wait for the slack between deadlines."""

    __slots__ = ('period_ns', 'callback', 'due_ns')

    def __init__(self, period_ns, callback, due_ns):
        self.period_ns, self.callback, self.due_ns = period_ns, callback, due_ns

    def runnable(self, now_ns, slack_ns):
        return self.due_ns <= now_ns and (slack_ns >= HOUSEKEEPING_SLACK_NS
                                          or now_ns - self.due_ns >= self.period_ns)

    def run(self, now_ns):
        self.callback()
        self.due_ns = max(self.due_ns + self.period_ns, now_ns)


#: the in-process delivery of each rclpy context (one DDS participant) of the process
_DELIVERIES = weakref.WeakKeyDictionary()


def local_delivery(context):
    """The LocalDelivery of an rclpy context (made on first use)."""
    delivery = _DELIVERIES.get(context)
    if delivery is None:
        delivery = _DELIVERIES[context] = LocalDelivery(compatible)
    return delivery


class SuiteNode(Node):
    """Base of every node of the suite: what run_nodes() asks of a node, and its small
    shared habits (a throttled warning)."""

    #: the node's default name
    NODE_NAME = None
    #: clutch_common.parameters.ParameterTable of the node (declares, --help, example file)
    PARAMETERS = None
    #: finish after every other node of the process (the recorder: it records their ends)
    FINISH_LAST = False
    #: at most one throttled WARN line per this interval [ns, steady clock]
    WARN_INTERVAL_NS = NS_PER_S

    def __init__(self, name, **kwargs):
        super().__init__(name, **kwargs)
        if self.PARAMETERS is not None:
            self.add_pre_set_parameters_callback(self.PARAMETERS.pre_set_parameters_callback)
            self.add_on_set_parameters_callback(self.PARAMETERS.set_parameters_callback)
        self.done = False           # the node's job is over: its process ends (see end())
        self.exit_code = EXIT_OK
        self.local_delivery = local_delivery(self.context)
        self.housekeeping = []      # Housekeeping tasks, run by the spin loop
        self._next_warn_ns = 0
        self._warnings_held_back = 0

    def create_suite_publisher(self, msg_type, topic, qos):
        """A publisher of CDR bytes (clutch_common.cdr) that hands them to the subscriptions
        of the process's nodes in-process and publishes over DDS when a subscriber outside
        the process listens (clutch_common.local_delivery)."""
        return self.local_delivery.publisher(lambda matched: self.create_publisher(
            msg_type, topic, qos, event_callbacks=PublisherEventCallbacks(matched=matched)))

    def create_suite_subscription(self, msg_type, topic, callback, qos, *, immediate=False, **kwargs):
        """A raw subscription (callback(bytes)) that also gets the process's own publications
        in-process (immediate: at the publish, for a callback that only stores the bytes;
        clutch_common.local_delivery); what other processes publish comes over DDS as usual."""
        resolved = self.resolve_topic_name(topic)
        sink = self.local_delivery.subscribe(resolved, msg_type, qos, callback, immediate)
        subscription = self.create_subscription(msg_type, resolved, self.local_delivery.dds_callback(sink),
                                                qos, raw=True, **kwargs)
        subscription.local_sink = sink
        self.local_delivery.recount(sink)
        return subscription

    def destroy_suite_subscription(self, subscription):
        self.local_delivery.unsubscribe(subscription.local_sink)
        self.destroy_subscription(subscription)

    def create_housekeeping(self, period_s, callback):
        """Run callback about every period_s [s, steady clock], in the slack between the
        process's deadlines (module doc of clutch_common.node_main); instead of a ROS timer
        for work that may wait a little (diagnostics, flushing, polling)."""
        period_ns = round(period_s * NS_PER_S)
        self.housekeeping.append(Housekeeping(period_ns, callback,
                                              time.monotonic_ns() + period_ns))

    @classmethod
    def example_defaults(cls):
        """Defaults the example params file shows for parameters with computed defaults."""
        return None

    def deadline_ns(self):
        """Next absolute deadline [ns, time.monotonic_ns] at which deadline_callback must run,
        or None. Asked after every event the spin loop serves, so a callback that makes a
        deadline appear is heard at once."""
        return None

    def end(self, exit_code=EXIT_OK):
        """The node's job is over (its process ends): done, with exit_code, at once."""
        self.done, self.exit_code = True, exit_code

    def deadline_callback(self, now_ns):
        """Called by the spin loop once now_ns >= deadline_ns()."""

    def finish(self, reason):
        """Called once when the process stops (reason: 'done', 'SIGINT', 'SIGTERM' or
        'failure'), before the node is destroyed: finish what the node was doing."""

    def warn_throttled(self, text):
        """WARN at most once per WARN_INTERVAL_NS; lines held back are counted in the next.
        (rclpy's throttle_duration_sec inspects the caller's frame on every call, also when
        it prints nothing: too slow for a 10 kHz stream of rejected input.)"""
        now = time.monotonic_ns()
        if now < self._next_warn_ns:
            self._warnings_held_back += 1
            return
        if self._warnings_held_back:
            text += f' ({self._warnings_held_back} more since the last warning)'
        self.get_logger().warn(text)
        self._next_warn_ns, self._warnings_held_back = now + self.WARN_INTERVAL_NS, 0


class NodeFailure(Exception):
    """A node raised inside a callback (a bug): the process exits 1 naming it."""

    def __init__(self, node_name, error):
        self.node_name = node_name
        self.error = error
        super().__init__(f'{node_name}: {type(error).__name__}: {error}')


def rcl_error_line(error):
    """rcl's error as one line for the user: its first line without rcl's source location
    ("..., at /project/src/rcl/arguments.c:352") and its empty "Error: error not set"."""
    line = str(error).splitlines()[0].split(', at /')[0]
    return line.replace('. Error: error not set', '')


def non_ros_args(argv, prog):
    """argv without its ROS arguments (rclpy.utilities.remove_ros_args); ROS arguments rcl
    cannot parse (``-p name:=`` without a value) end the process with one line, exit 2."""
    try:
        return remove_ros_args(argv)
    except RuntimeError as error:          # rclpy's RCLInvalidROSArgsError
        print(f'{prog}: error: {rcl_error_line(error)}', file=sys.stderr)
        sys.exit(EXIT_USAGE)


def parse_help(argv, prog, description, node_classes, epilog=''):
    """--help for executables configured with ROS parameters (exits 0 after printing), and
    --example-params: print an example --params-file with every parameter at its default."""
    tables = [cls for cls in node_classes if cls.PARAMETERS is not None]
    sections = [f'parameters of {cls.NODE_NAME} '
                f'(--ros-args -p name:=value, or --params-file FILE):\n{cls.PARAMETERS.help_text()}'
                for cls in tables]
    sections.append('exit codes: 0 done or stopped (Ctrl-C / SIGTERM, any number of times), '
                    '1 a node failed, 2 invalid parameters')
    if epilog:
        sections.append(epilog)
    parser = argparse.ArgumentParser(prog=prog, description=description,
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='\n\n'.join(sections))
    parser.add_argument('--example-params', action='store_true',
                        help='print an example --params-file (every parameter at its default) and exit')
    if parser.parse_args(non_ros_args(argv, prog)[1:]).example_params:
        for cls in tables:
            print(cls.PARAMETERS.example_yaml(
                cls.NODE_NAME, f'Example parameters of {cls.NODE_NAME} (generated by '
                f'{prog} --example-params); load with --ros-args --params-file <this file>',
                cls.example_defaults()), end='')
        sys.exit(0)


def node_of_traceback(error, nodes):
    """The node whose code raised error: the innermost frame that belongs to one of nodes."""
    found = None
    tb = error.__traceback__
    while tb is not None:
        owner = tb.tb_frame.f_locals.get('self')
        if any(owner is node for node in nodes):
            found = owner
        tb = tb.tb_next
    return found


def _spin(executor, nodes, stop):
    tasks = [task for node in nodes for task in node.housekeeping] + garbage_collection()
    deliveries = list({id(node.local_delivery): node.local_delivery for node in nodes}.values())
    queues = [delivery.queue for delivery in deliveries]   # any(queues): a message is queued
    timed = [node for node in nodes if type(node).deadline_ns is not SuiteNode.deadline_ns]
    clock = time.monotonic_ns
    spin_once = executor.spin_once
    max_wait_ns = round(MAX_WAIT_S * NS_PER_S)

    def serve_local(budget_ns=None):
        for delivery in deliveries:
            delivery.drain(budget_ns, clock)

    # a wake-up runs a few hundred lines of Python with cold caches: this loop asks each
    # node's deadline once where nothing ran since (it cannot have moved), and builds no
    # generator, so that its own cost is a small part of a period
    next_task_ns = min(task.due_ns for task in tasks)
    while stop.reason is None:
        if any([node.done for node in nodes]):
            return
        now = clock()
        deadlines, served = [], False
        for node in timed:
            deadline = node.deadline_ns()
            if deadline is not None and deadline <= now:
                node.deadline_callback(now)
                serve_local()          # the period's messages and their answers, in this wake-up
                now, served = clock(), True
            deadlines.append(deadline)
        if any(queues):
            serve_local(LOCAL_SLICE_NS)
            now, served = clock(), True
        if served:     # what was served may have started or moved a deadline (a realtime t = 0)
            deadlines = [node.deadline_ns() for node in timed]
        deadlines = [deadline for deadline in deadlines if deadline is not None]
        next_deadline = min(deadlines) if deadlines else None
        if now >= next_task_ns:
            slack_ns = HOUSEKEEPING_SLACK_NS if next_deadline is None else next_deadline - now
            for task in tasks:     # (the due time looked at here: most tasks are not due)
                if task.due_ns <= now and task.runnable(now, slack_ns):
                    task.run(now)
                    serve_local()
                    now = clock()
                    slack_ns = HOUSEKEEPING_SLACK_NS if next_deadline is None else next_deadline - now
            next_task_ns = min([task.due_ns for task in tasks])
        if any(queues):
            timeout_ns = 0
        else:
            wake = min(now + max_wait_ns, _task_wake(next_task_ns, next_deadline, now),
                       _coalesced(deadlines, now + max_wait_ns))
            timeout_ns = max(0, wake - now)
        # one DDS event (another process's message, a service, a timer), or the timeout:
        # spin_once, because Jazzy's EventsExecutor leaks about 32 bytes per
        # spin_until_future_complete call (100 000 calls +3.1 MiB), spin_once none
        spin_once(timeout_sec=timeout_ns / NS_PER_S)


def _task_wake(next_task_ns, next_deadline, now_ns):
    """When to wake for the next housekeeping task: at its due time (now, for a task
    overdue) when the next deadline is more than TASK_WAIT_NS after it; else at that
    deadline, after whose work the task runs in the same wake-up. (An overdue task that
    could not run because the deadline was too close used to mean a wake-up now, again
    and again until the deadline: spin_once with no timeout, 4 times a period in some runs.)"""
    due = max(next_task_ns, now_ns)
    if next_deadline is None or next_deadline - due > TASK_WAIT_NS:
        return due
    return next_deadline


def _coalesced(deadlines, default):
    """The wake-up for the earliest deadline, moved to the last of those within
    COALESCE_NS after it: deadlines of several nodes a few microseconds apart (two clocks'
    readings of one period grid) are served in one wake-up instead of two."""
    if not deadlines:
        return default
    wake = min(deadlines)
    if len(deadlines) == 1:
        return wake
    for deadline in sorted(deadlines):
        if wake < deadline <= wake + COALESCE_NS:
            wake = deadline
    return wake


def garbage_collection():
    """The collector as housekeeping: automatic collections (which start at whatever
    allocation happens to cross a threshold, a deadline's included) are switched off, and
    the young generations are collected every GC_YOUNG_PERIOD_NS and everything every
    GC_FULL_PERIOD_NS, in the slack. The objects of the start-up were frozen before."""
    gc.disable()
    now = time.monotonic_ns()
    return [Housekeeping(GC_YOUNG_PERIOD_NS, lambda: gc.collect(1), now + GC_YOUNG_PERIOD_NS),
            Housekeeping(GC_FULL_PERIOD_NS, gc.collect, now + GC_FULL_PERIOD_NS)]


def spin_nodes(executor, nodes, stop):
    """The spin loop; raises NodeFailure naming the node whose callback raised."""
    try:
        _spin(executor, nodes, stop)
    except ExternalShutdownException:
        pass
    except Exception as error:      # a bug in a callback: name the node, keep the traceback
        node = node_of_traceback(error, nodes)
        raise NodeFailure(node.get_name() if node is not None else 'unknown node', error) from error


def finish_nodes(executor, nodes, reason, prog):
    """finish() every node (FINISH_LAST ones after the others had DRAIN_S to deliver);
    returns the exit code its failures give."""
    code = EXIT_OK
    first = [node for node in nodes if not node.FINISH_LAST]
    last = [node for node in nodes if node.FINISH_LAST]
    deliveries = {id(node.local_delivery): node.local_delivery for node in nodes}.values()
    for group in (first, last):
        for node in group:
            try:
                node.finish(reason)
                for delivery in deliveries:     # its last messages reach the others
                    delivery.drain()
            except Exception:        # report, and still finish the others (the bag!)
                print(f'{prog}: FAILED {node.get_name()} while finishing:\n{traceback.format_exc()}',
                      file=sys.stderr, flush=True)
                code = EXIT_FAILED
        if group is first and last and executor is not None:
            deadline = time.monotonic() + DRAIN_S
            while time.monotonic() < deadline:
                try:
                    executor.spin_once(timeout_sec=0.02)
                    for delivery in deliveries:
                        delivery.drain()
                except Exception:     # a callback failing now must not cost the bag
                    break
    return code


def freeze_startup_objects():
    """Move what start-up made (modules, the compiled kernel, node objects) out of the
    garbage collector's reach: its full collections then scan only what the run makes, and
    take microseconds instead of the tens of milliseconds that would stall a 1 kHz period."""
    gc.collect()
    gc.freeze()


def run_nodes(node_classes, args=None, *, prog, description, epilog=''):
    """Run the nodes of node_classes in one process (module doc); returns the exit code."""
    argv = list(sys.argv if args is None else args)
    parse_help(argv, prog, description, node_classes, epilog)
    stop = stop_request()
    middleware.prepare()
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as error:          # e.g. an unreadable --params-file
        print(f'{prog}: error: {rcl_error_line(error)}', file=sys.stderr)
        return EXIT_USAGE
    nodes, executor, code, reason = [], None, EXIT_OK, None
    try:
        for node_class in node_classes:
            if stop.reason is not None:
                break
            nodes.append(node_class())
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        freeze_startup_objects()
        spin_nodes(executor, nodes, stop)
        reason = stop.reason or 'done'
        code = max([EXIT_OK] + [node.exit_code for node in nodes if node.done])
    except (StartupError, ParameterException, NameValidationException) as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        code, reason = EXIT_USAGE, 'failure'
    except NodeFailure as failure:
        traceback.print_exception(failure.error, file=sys.stderr)
        print(f'{prog}: FAILED {failure}', file=sys.stderr, flush=True)
        code, reason = EXIT_FAILED, 'failure'
    finally:
        code = max(code, finish_nodes(executor, nodes, reason or stop.reason or 'failure', prog))
        # what had to be done is done (the bag finalized): tearing DDS down must not keep
        # the process alive (a participant whose deletion waits on a peer)
        watchdog = threading.Timer(EXIT_GRACE_S, _exit_now, (prog, code))
        watchdog.daemon = True
        watchdog.start()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        middleware.remove_stale(exiting=True)   # what killed processes left (a runner killed with -9)
        watchdog.cancel()
    return code


def _exit_now(prog, code):
    print(f'{prog}: the middleware did not shut down within {EXIT_GRACE_S:g} s after the '
          'nodes finished; exiting anyway', file=sys.stderr, flush=True)
    os._exit(code)
