"""The 3D scene of a three-process run: recorded in run.mcap, served live with --live, and the run unchanged by it.

Two short s1 runs, both recorded: one with ``--live`` and a real WebSocket client (the ``websockets``
package speaking the Foxglove protocol) subscribed to ``/scene`` while it goes, one without.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from conftest import REPO_ROOT

pytestmark = pytest.mark.slow     # two recorded runs, about 40 s: the default suite is at its 10-minute budget

DURATION_S = 3.0
ENV = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
SUBPROTOCOL = 'foxglove.sdk.v1'          # the protocol foxglove-sdk's server speaks (Foxglove WebSocket)
MESSAGE_DATA_OPCODE = 1                  # binary frame: opcode u8, subscription id u32, log time u64, payload


class SceneClient(threading.Thread):
    """Finds the live view's address in the recorder's log, connects, subscribes to /scene, keeps every message."""

    def __init__(self, record_log: pathlib.Path, deadline_s: float):
        super().__init__(daemon=True)
        self.record_log, self.deadline_s = record_log, deadline_s
        self.url: str | None = None
        self.frames: list[tuple[int, bytes]] = []       # (log time ns, payload)
        self.advertised: set[str] = set()
        self.error: str | None = None
        self.log: list[str] = []                        # what happened, for a failure's message

    def run(self) -> None:
        try:
            self._run()
        except Exception as exc:      # the test reports it
            self.error = repr(exc)

    def _find_url(self) -> str | None:
        while time.monotonic() < self.deadline_s:
            text = self.record_log.read_text() if self.record_log.exists() else ''
            if found := re.search(r'live view on (ws://\S+)', text):
                return found.group(1)
            time.sleep(0.1)
        return None

    def _run(self) -> None:
        from websockets.exceptions import ConnectionClosed
        from websockets.sync.client import connect

        self.url = self._find_url()
        if self.url is None:
            self.error = f'no live view address in {self.record_log}'
            return
        ws = None
        while ws is None and time.monotonic() < self.deadline_s:
            try:
                ws = connect(self.url, subprotocols=[SUBPROTOCOL], open_timeout=2)
            except OSError:
                time.sleep(0.2)
        if ws is None:
            self.error = f'could not connect to {self.url}'
            return
        self.log.append(f'connected at {time.monotonic():.1f}')
        with ws:
            subscribed = False
            scene_channel, sub_id, last_data_s = None, 0, time.monotonic()
            while time.monotonic() < self.deadline_s:
                if subscribed and not self.frames and time.monotonic() - last_data_s > 2.0:
                    # the server can refuse a subscription made right after the advertisement ("unknown
                    # channel"); a client that saw nothing for 2 s subscribes again
                    sub_id += 1
                    ws.send(json.dumps({'op': 'subscribe',
                                        'subscriptions': [{'id': sub_id, 'channelId': scene_channel}]}))
                    self.log.append(f'subscribed again at {time.monotonic():.1f}')
                    last_data_s = time.monotonic()
                try:
                    frame = ws.recv(timeout=1.0)
                except TimeoutError:
                    continue
                except ConnectionClosed as exc:
                    self.log.append(f'closed at {time.monotonic():.1f}: {exc}')
                    return
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg.get('op') == 'advertise':
                        for channel in msg['channels']:
                            self.advertised.add(channel['topic'])
                            if channel['topic'] == '/scene' and not subscribed:
                                scene_channel, sub_id = channel['id'], 1
                                ws.send(json.dumps({'op': 'subscribe',
                                                    'subscriptions': [{'id': sub_id, 'channelId': scene_channel}]}))
                                subscribed, last_data_s = True, time.monotonic()
                                self.log.append(f'subscribed at {time.monotonic():.1f}')
                elif frame[0] == MESSAGE_DATA_OPCODE:
                    _, sub, log_ns = struct.unpack_from('<BIQ', frame)
                    if 1 <= sub <= sub_id:
                        self.frames.append((log_ns, bytes(frame[13:])))


def _run(out, extra=()):
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out', str(out), '--duration',
         str(DURATION_S), '--no-snapshots', *extra], env=ENV, capture_output=True, text=True, timeout=300)
    assert (out / 'metrics.json').exists(), result.stderr[-3000:]
    return json.loads((out / 'metrics.json').read_text()), np.load(out / 'timeseries.npz')


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    live_dir = tmp_path_factory.mktemp('live')
    client = SceneClient(live_dir / 'record.log', time.monotonic() + 240)
    client.start()
    # the recorder picks a free port; paced to the wall clock, as a person watching it runs, so the client has the
    # run's whole duration to connect and subscribe (lockstep either way: the same results)
    live = _run(live_dir, ('--live', '--live-port', '0', '--realtime'))
    client.join(timeout=10)
    plain_dir = tmp_path_factory.mktemp('plain')
    plain = _run(plain_dir)
    return {'live': (live_dir, *live), 'plain': (plain_dir, *plain), 'client': client}


def _decoded(path, topics):
    """(topic, message) of ``topics`` in file order, read and decoded by the mcap packages alone."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=topics):
            yield channel.topic, msg


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_recorded_scene_puts_each_pelvis_and_the_object_where_odometry_and_object_pose_say(runs):
    from coop_sim.scene import OBJECT_FRAME_NS, SCENE_PERIOD_NS

    run_dir, metrics, _ = runs['plain']
    assert metrics['completed'], metrics['end_reason']
    agents = ('leader', 'follower')
    truth: dict[str, dict[int, tuple]] = {}
    scenes = []
    topics = ['/scene', '/object/pose'] + [f'/{a}/odom' for a in agents]
    for topic, msg in _decoded(run_dir / 'run.mcap', topics):
        if topic == '/scene':
            scenes.append(msg)
            continue
        pose = msg.pose.pose if topic.endswith('odom') else msg.pose
        p, o = pose.position, pose.orientation
        truth.setdefault(topic, {})[_ns(msg.header.stamp)] = (p.x, p.y, p.z, o.w, o.x, o.y, o.z)
    stamps = [_ns(s.markers[0].header.stamp) for s in scenes]
    n_ticks = int(round(DURATION_S / 0.01))
    assert stamps == list(range(0, n_ticks * 10_000_000, SCENE_PERIOD_NS))       # every scene instant, once
    for scene, stamp in zip(scenes, stamps, strict=True):
        assert scene.markers[0].action == 3                                        # DELETEALL, then the scene
        by_ns = {}
        for mk in scene.markers[1:]:
            assert mk.header.frame_id == 'world' and _ns(mk.header.stamp) == stamp
            by_ns.setdefault(mk.ns, []).append(mk)
        frames = {f'{a}/pelvis': f'/{a}/odom' for a in agents} | {OBJECT_FRAME_NS: '/object/pose'}
        for ns, topic in frames.items():
            (mk,) = by_ns[ns]
            p, o = mk.pose.position, mk.pose.orientation
            np.testing.assert_allclose((p.x, p.y, p.z, o.w, o.x, o.y, o.z), truth[topic][stamp], atol=1e-9,
                                       err_msg=f'{ns} at {stamp} ns')
        for a in agents:
            assert len(by_ns[a]) >= 30                                             # every link of each robot
            feet_z = [mk.pose.position.z for mk in by_ns[a] if mk.type == 1 and mk.scale.z < 0.05]
            assert feet_z and min(feet_z) < 0.05                                   # its feet on the floor
            if stamp >= 100_000_000:           # the agents' first gait states come after their first answer
                assert len(by_ns.get(f'{a}/com', ())) == 1 and len(by_ns.get(f'{a}/zmp', ())) == 1, (a, stamp)
        assert len(by_ns['object']) >= 1
    later = scenes[-1]
    assert {mk.ns for mk in later.markers} >= {'leader/footsteps', 'follower/footsteps'}


def test_layout_plots_fields_that_the_recording_has(runs):
    run_dir = runs['plain'][0]
    layout = json.loads((REPO_ROOT / 'docs' / 'foxglove_layout.json').read_text())
    paths = [s['value'] for k, c in layout['configById'].items() if k.startswith('Plot') for s in c['paths']]
    first = {}
    topics = sorted({p.split('.', 1)[0] for p in paths})
    for topic, msg in _decoded(run_dir / 'run.mcap', topics):
        first.setdefault(topic, msg)
    assert sorted(first) == topics
    for path in paths:
        topic, fields = path.split('.', 1)
        value = first[topic]
        for name in fields.split('.'):
            value = getattr(value, name)
        assert isinstance(value, float), path


def test_live_view_serves_the_scene_while_the_run_goes(runs):
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import MarkerArray

    client = runs['client']
    assert client.error is None, client.error
    assert {'/scene', '/follower/odom', '/follower/wrench/left'} <= client.advertised, sorted(client.advertised)
    times = np.array([t for t, _ in client.frames])
    seen = (len(times), times[:3], times[-3:], client.log)
    assert len(times) >= 25 and times[-1] - times[0] >= 1_000_000_000, seen          # at least 1 s of the run
    assert np.all(np.diff(times) > 0), seen
    scene = deserialize_message(client.frames[-1][1], MarkerArray)
    assert {'leader/pelvis', 'follower/pelvis', 'object/frame'} <= {mk.ns for mk in scene.markers}


def test_run_is_the_same_with_and_without_the_live_view(runs):
    _, m_live, s_live = runs['live']
    _, m_plain, s_plain = runs['plain']
    assert m_live['completed'] and m_plain['completed']
    for agent in ('leader', 'follower'):
        a, b = s_live[f'landed_{agent}'], s_plain[f'landed_{agent}']
        assert len(a) == len(b) >= 2, agent
        np.testing.assert_array_equal(a[:, 3:], b[:, 3:])                          # same feet at the same ticks
        # two lockstep runs of the same code differ by solver round-off (measured in process: up to 0.18 mm and
        # 1.8 mrad in a footstep); the same bounds as the three-process determinism test
        np.testing.assert_allclose(a[:, :2], b[:, :2], atol=1e-3)
        np.testing.assert_allclose(a[:, 2], b[:, 2], atol=1e-2)
    for key in ('object_path_rmse_m', 'max_follower_hand_force_n'):
        assert m_live[key] == pytest.approx(m_plain[key], abs=1e-5), key
