"""Separate hosts on one machine: a network namespace per process, veth links to one bridge, a private subnet.

:class:`Hosts` creates, for one run, a Linux bridge and per host (``sim``, ``leader``, each follower, ``record``)
a network namespace holding the inner end of a veth pair (``eth0``, an address of the run's own /24 in
10.200.0.0/13, loopback up, the multicast route on ``eth0``) whose outer end is on the bridge; it removes all of
it on exit, also after an error or Ctrl-C. A process joins its host through ``ip netns exec``.

DDS (rmw_fastrtps_cpp) is given a Fast DDS XML profile with the built-in transports off and one UDPv4 transport
(:func:`write_fastdds_profile`): no shared memory, so every message between two hosts crosses the veth links and
the bridge (the interfaces' byte counters, :meth:`Hosts.traffic`, show it). Discovery is the standard multicast
on the subnet (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``). Needs root and ``ip`` (iproute2) with network
namespaces; :func:`hosts_problem` says what is missing.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

SUBNET_BASE = (10, 200)        # run subnets 10.200.0.0/24 ... 10.207.255.0/24
FASTDDS_PROFILE_FILE = 'fastdds_hosts.xml'

FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<!-- coop_sim.hosts: UDPv4 only (no shared memory, no data sharing): every message crosses the network stack -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>coop_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="coop_hosts_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>coop_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="coop_hosts_writer" is_default_profile="true">
      <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
    </data_writer>
    <data_reader profile_name="coop_hosts_reader" is_default_profile="true">
      <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
    </data_reader>
  </profiles>
</dds>
"""


class HostsError(RuntimeError):
    """The namespaces or links could not be made; the message says what is needed."""


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    result = subprocess.run(['ip', *args], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise HostsError(f'ip {" ".join(args)}: {result.stderr.strip() or result.returncode}')
    return result


def hosts_problem() -> str | None:
    """Why separate hosts cannot be made here (not root, no ``ip``, no network namespaces); None if they can."""
    if os.geteuid() != 0:
        return ('--hosts needs root (it creates network namespaces, veth links and a bridge): run it as root, or '
                'with sudo')
    if shutil.which('ip') is None:
        return '--hosts needs the ip command (iproute2: apt-get install iproute2)'
    probe = f'coopprobe{os.getpid()}'
    made = _ip('netns', 'add', probe, check=False)
    if made.returncode != 0:
        return f'--hosts: network namespaces cannot be created here (ip netns add: {made.stderr.strip()})'
    _ip('netns', 'delete', probe, check=False)
    return None


def write_fastdds_profile(path: pathlib.Path) -> pathlib.Path:
    path.write_text(FASTDDS_PROFILE)
    return path


def dds_environment(profile: pathlib.Path) -> dict[str, str]:
    """The environment that puts rmw_fastrtps_cpp on UDP over the run's subnet."""
    return {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile), 'FASTDDS_DEFAULT_PROFILES_FILE': str(profile),
            'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}


def _subnet_in_use(prefix: str) -> bool:
    out = _ip('-o', 'addr', check=False).stdout + _ip('-o', 'route', check=False).stdout
    return f' {prefix}.' in out


class Hosts:
    """The namespaces of one run (a context manager): ``with Hosts(['sim', 'leader', ...]) as hosts: ...``."""

    def __init__(self, names: list[str], run_id: int | None = None):
        self.names = list(names)
        self.run_id = (os.getpid() if run_id is None else run_id) % 2048
        self.bridge = f'coopbr{self.run_id}'
        self.netns = {n: f'coop{self.run_id}-{n}' for n in self.names}
        self.outer = {n: f'coop{self.run_id}v{i}' for i, n in enumerate(self.names)}
        third = self.run_id % 256
        self.prefix = f'{SUBNET_BASE[0]}.{SUBNET_BASE[1] + self.run_id // 256}.{third}'
        self.address = {n: f'{self.prefix}.{10 + i}' for i, n in enumerate(self.names)}
        self._made: list[tuple[str, str]] = []

    def __enter__(self) -> Hosts:
        problem = hosts_problem()
        if problem is not None:
            raise HostsError(problem)
        if _subnet_in_use(self.prefix):
            raise HostsError(f'--hosts: the subnet {self.prefix}.0/24 is already in use (another run?)')
        try:
            self._create()
        except BaseException:
            self.remove()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.remove()

    def _create(self) -> None:
        _ip('link', 'add', 'name', self.bridge, 'type', 'bridge', 'mcast_snooping', '0')
        self._made.append(('link', self.bridge))
        _ip('link', 'set', self.bridge, 'up')
        for name in self.names:
            ns, outer = self.netns[name], self.outer[name]
            _ip('netns', 'add', ns)
            self._made.append(('netns', ns))
            _ip('link', 'add', outer, 'type', 'veth', 'peer', 'name', 'eth0', 'netns', ns)
            self._made.append(('link', outer))
            _ip('link', 'set', outer, 'master', self.bridge, 'up')
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
            _ip('-n', ns, 'addr', 'add', f'{self.address[name]}/24', 'dev', 'eth0')
            _ip('-n', ns, 'link', 'set', 'eth0', 'up', 'multicast', 'on')
            _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', 'eth0')

    def remove(self) -> None:
        """Delete every namespace and link this run made (the veth pairs go with their namespaces)."""
        for kind, name in reversed(self._made):
            if kind == 'netns':
                _ip('netns', 'delete', name, check=False)
            else:
                _ip('link', 'delete', name, check=False)
        self._made.clear()

    def command(self, name: str, cmd: list[str]) -> list[str]:
        """``cmd`` run on host ``name`` (in its namespace)."""
        return ['ip', 'netns', 'exec', self.netns[name], *cmd]

    def traffic(self) -> dict[str, dict[str, int]]:
        """Per host, the bytes and packets its ``eth0`` sent and received so far."""
        out = {}
        for name, ns in self.netns.items():
            stats = {}
            for key in ('tx_bytes', 'rx_bytes', 'tx_packets', 'rx_packets'):
                r = subprocess.run(['ip', 'netns', 'exec', ns, 'cat', f'/sys/class/net/eth0/statistics/{key}'],
                                   capture_output=True, text=True)
                stats[key] = int(r.stdout.strip()) if r.returncode == 0 and r.stdout.strip() else -1
            out[name] = stats
        return out

    def description(self) -> dict:
        return {'bridge': self.bridge, 'subnet': f'{self.prefix}.0/24',
                'hosts': {n: {'netns': self.netns[n], 'address': self.address[n]} for n in self.names}}
