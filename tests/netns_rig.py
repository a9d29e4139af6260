"""Hosts made of Linux network namespaces, for tests that run the suite across machines.

A `Rig` is one layer-2 link: a bridge in a namespace of its own (the switch) and, per
host, a namespace whose ``eth0`` is a veth plugged into that bridge, with an address of
the rig's own subnet (RIG_SUBNET: it exists only inside these namespaces). Processes run
in a host with `Host.argv` (``ip netns exec``); `Host.cut` / `Host.restore` set the host's
link down and up, as a pulled and re-plugged cable. Every namespace is deleted by
`Rig.close` (the processes in them must be stopped first), and namespaces a killed test
run left behind are deleted when the next rig is made.

Needs root (CAP_SYS_ADMIN, CAP_NET_ADMIN) and iproute2; `Rig` raises RigUnavailable naming
what is missing, and the tests fail with it rather than pass without having run.
"""
import os
import shutil
import subprocess

PREFIX = 'clutchhil'
RIG_SUBNET = '10.77.0'          # the hosts are RIG_SUBNET.1, .2, ... /24


class RigUnavailable(RuntimeError):
    """This machine cannot make network namespaces (not root, no iproute2, ...)."""


def _ip(*args, check=True):
    done = subprocess.run(['ip', *args], capture_output=True, text=True)
    if check and done.returncode != 0:
        raise RigUnavailable(f"'ip {' '.join(args)}' failed: {done.stderr.strip()}")
    return done.stdout


def _remove_stale_namespaces():
    """Namespaces of earlier test runs whose process is gone."""
    for line in _ip('netns', 'list').splitlines():
        name = line.split()[0] if line.strip() else ''
        parts = name.split('-')
        if len(parts) == 3 and parts[0] == PREFIX and parts[1].isdigit():
            if not os.path.exists(f'/proc/{parts[1]}'):
                _ip('netns', 'del', name, check=False)


class Host:
    """One machine of the rig: a network namespace with eth0 at `address`."""

    def __init__(self, namespace, address):
        self.namespace = namespace
        self.address = address

    def argv(self, *command):
        """The command line that runs command on this host."""
        return ['ip', 'netns', 'exec', self.namespace, *map(str, command)]

    def cut(self):
        """The cable pulled: this host's link down (nothing in or out)."""
        _ip('-n', self.namespace, 'link', 'set', 'eth0', 'down')

    def restore(self):
        _ip('-n', self.namespace, 'link', 'set', 'eth0', 'up')


class Rig:
    """A switch and hosts on it; a context manager that deletes what it made."""

    def __init__(self):
        if os.geteuid() != 0:
            raise RigUnavailable('network namespaces need root (this test runs as uid '
                                 f'{os.geteuid()})')
        if shutil.which('ip') is None:
            raise RigUnavailable("iproute2's 'ip' is not installed")
        _remove_stale_namespaces()
        self.tag = f'{PREFIX}-{os.getpid()}'
        self.namespaces = []
        self.hosts = {}
        self.switch = self._namespace('switch')
        _ip('-n', self.switch, 'link', 'add', 'br0', 'type', 'bridge')
        _ip('-n', self.switch, 'link', 'set', 'br0', 'up')

    def _namespace(self, name):
        namespace = f'{self.tag}-{name}'
        _ip('netns', 'add', namespace)
        self.namespaces.append(namespace)
        _ip('-n', namespace, 'link', 'set', 'lo', 'up')
        return namespace

    def add_host(self, name):
        """A host on the switch, at the next address of the subnet."""
        namespace = self._namespace(name)
        address = f'{RIG_SUBNET}.{len(self.hosts) + 1}'
        port = f'p{os.getpid() % 100000}{len(self.hosts)}'     # the switch's side (<= 15 chars)
        _ip('link', 'add', 'eth0', 'netns', namespace, 'type', 'veth',
            'peer', 'name', port, 'netns', self.switch)
        _ip('-n', namespace, 'addr', 'add', f'{address}/24', 'dev', 'eth0')
        _ip('-n', namespace, 'link', 'set', 'eth0', 'up')
        _ip('-n', self.switch, 'link', 'set', port, 'master', 'br0')
        _ip('-n', self.switch, 'link', 'set', port, 'up')
        self.hosts[name] = host = Host(namespace, address)
        return host

    def close(self):
        for namespace in reversed(self.namespaces):
            _ip('netns', 'del', namespace, check=False)
        self.namespaces = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
