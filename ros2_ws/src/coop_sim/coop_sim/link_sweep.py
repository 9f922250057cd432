"""A scenario over a grid of one agent's link impairments (one-way latency x loss): completed or not, the
follower velocity RMSE, the peak hand force and the link's counters (:mod:`coop_sim.network`).

Each grid point is the scenario with ``--link AGENT:LATENCY_MS:JITTER_MS:LOSS_PCT`` (both directions, the whole
run; the jitter a fraction of the latency), run in one process (the same loop, roles and link as the ROS run:
the link is on the sim clock) or, with ``ros``, as separate processes through ``scripts/run_scenario.py``.
"""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import time
from collections.abc import Sequence

from coop_sim.network import COUNTERS, LinkOption, scenario_with_links

TABLE_COUNTERS = ('sensors_lost', 'sensors_stale', 'sensor_periods_missed', 'commands_lost', 'commands_late',
                  'commands_stale', 'command_held_periods', 'servo_hold_periods')


def grid_point(scenario_name: str, link: LinkOption, out: pathlib.Path, duration_s: float | None,
               ros_runner: pathlib.Path | None) -> dict:
    """One grid point's row (its metrics.json in ``out``)."""
    from coop_sim.scenario import load_scenario

    out.mkdir(parents=True, exist_ok=True)
    if ros_runner is not None:
        cmd = [sys.executable, str(ros_runner), scenario_name, '--out', str(out), '--no-record', '--no-snapshots',
               '--link', f'{link.agent}:{link.latency_ms}:{link.jitter_ms}:{link.loss_pct}']
        if duration_s is not None:
            cmd += ['--duration', str(duration_s)]
        subprocess.run(cmd, capture_output=True, text=True)
        path = out / 'metrics.json'
        metrics = json.loads(path.read_text()) if path.exists() else {'end_reason': 'no metrics'}
    else:
        from coop_sim.inprocess import run_inprocess

        scenario = scenario_with_links(load_scenario(scenario_name), [link], out / 'scenario.yaml')
        metrics = run_inprocess(scenario, duration_s, out=out)
    counts = (metrics.get('network') or {}).get(link.agent) or dict.fromkeys(COUNTERS, 0)
    return {'latency_ms': link.latency_ms, 'jitter_ms': link.jitter_ms, 'loss_pct': link.loss_pct,
            'completed': bool(metrics.get('completed')), 'end_reason': metrics.get('end_reason'),
            'sim_time_s': metrics.get('sim_time_s'),
            'follower_velocity_rmse_mps': metrics.get('follower_velocity_rmse_mps'),
            'max_follower_hand_force_n': metrics.get('max_follower_hand_force_n'),
            'object_path_rmse_m': metrics.get('object_path_rmse_m'),
            'counts': {k: counts.get(k, 0) for k in COUNTERS}}


def run_link_grid(scenario_name: str, out: pathlib.Path, agent: str = 'follower',
                  latencies_ms: Sequence[float] = (0, 2, 5, 10), losses_pct: Sequence[float] = (0, 1, 5),
                  jitter_fraction: float = 0.2, duration_s: float | None = None,
                  ros_runner: pathlib.Path | None = None) -> dict:
    """Every (latency, loss) pair into ``out/lat<L>_loss<P>/``, then ``out/link_grid.json`` and ``link_grid.md``."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    wall0 = time.monotonic()
    pairs = [(lat, loss) for lat in latencies_ms for loss in losses_pct]
    for n, (lat, loss) in enumerate(pairs, 1):
        link = LinkOption(agent, float(lat), float(lat) * jitter_fraction, float(loss))
        row = grid_point(scenario_name, link, out / f'lat{lat:g}_loss{loss:g}', duration_s, ros_runner)
        rows.append(row)
        print(f'[{n}/{len(pairs)}] {agent} {lat:g} ms +-{link.jitter_ms:g}, {loss:g} % loss: '
              f'{"completed" if row["completed"] else row["end_reason"]} ({time.monotonic() - wall0:.0f} s wall)',
              file=sys.stderr, flush=True)
    grid = {'scenario': scenario_name, 'agent': agent, 'jitter_fraction': jitter_fraction, 'duration_s': duration_s,
            'mode': 'ros' if ros_runner is not None else 'inprocess', 'rows': rows}
    (out / 'link_grid.json').write_text(json.dumps(grid, indent=1))
    (out / 'link_grid.md').write_text(grid_markdown(grid))
    return grid


def _f(v, fmt: str) -> str:
    return '-' if v is None else format(v, fmt)


def grid_markdown(grid: dict) -> str:
    lines = [f"# {grid['scenario']}: {grid['agent']}'s link, one-way latency x loss ({grid['mode']})", '',
             '| latency ms (jitter) | loss % | result | follower vel RMSE m/s | peak hand force N | '
             + ' | '.join(TABLE_COUNTERS) + ' |',
             '|---|---|---|---|---|' + '---|' * len(TABLE_COUNTERS)]
    for r in grid['rows']:
        result = 'completed' if r['completed'] else f"{r['end_reason']} at {_f(r['sim_time_s'], '.1f')} s"
        lines.append(f"| {r['latency_ms']:g} (+-{r['jitter_ms']:g}) | {r['loss_pct']:g} | {result} | "
                     f"{_f(r['follower_velocity_rmse_mps'], '.4f')} | {_f(r['max_follower_hand_force_n'], '.1f')} | "
                     + ' | '.join(str(r['counts'][k]) for k in TABLE_COUNTERS) + ' |')
    return '\n'.join(lines) + '\n'
