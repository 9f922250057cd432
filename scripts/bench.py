"""Timing bench of the whole stack: IS-MPC vs a dense baseline, footsteps, WBC, messages, physics, and s1's RTF.

The benches themselves are :mod:`coop_sim.timing_bench` (what each one times is told there); this is
their command line and report.
"""

from __future__ import annotations

import argparse
import json
import sys

from coop_control.ismpc import MpcParams
from coop_sim.timing_bench import bench_footsteps, bench_mpc, bench_ros, bench_s1, bench_stack, fmt_row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--ticks', type=int, default=2000, help='control ticks of the walking plan (default 2000)')
    parser.add_argument('--json', metavar='FILE', help='write the figures to FILE as JSON')
    parser.add_argument('--no-baseline', action='store_true', help='skip the dense ProxSuite baseline')
    parser.add_argument('--no-footsteps', action='store_true', help='skip the follower footstep planner')
    parser.add_argument('--stack-ticks', type=int, default=1000,
                        help='control ticks of the whole-stack bench on s1 (default 1000; 0: skip)')
    parser.add_argument('--s1', type=float, default=0.0, metavar='S',
                        help='also run S seconds of s1 with three processes and report its real-time factor')
    parser.add_argument('--ros', action='store_true',
                        help='only the ROS bench: s1 over three processes, per process p50/p99 of publish, latency, '
                             'conversion, control and idle, and the real-time factor (JSON key "ros")')
    parser.add_argument('--ros-duration', type=float, default=20.0, metavar='S',
                        help='sim seconds of the --ros run (default 20)')
    parser.add_argument('--record', action='store_true', help='--ros: with the recorder (run.mcap)')
    parser.add_argument('--realtime', action='store_true', help='--ros: paced to the wall clock (reports the slip)')
    args = parser.parse_args(argv)
    if args.stack_ticks < 0 or args.s1 < 0:
        parser.error('--stack-ticks and --s1 must not be negative')
    if args.ticks < 2:
        parser.error('--ticks must be at least 2')
    if not args.ros_duration > 0:
        parser.error('--ros-duration must be positive')
    if (args.record or args.realtime) and not args.ros:
        parser.error('--record and --realtime go with --ros')
    if args.ros:
        return ros_report(args)

    print(f'IS-MPC bench: {args.ticks} ticks, C = {MpcParams().horizon_samples}, straight walk 0.1 m/s', flush=True)
    report: dict = {'ticks': args.ticks}
    straight = bench_mpc(args.ticks, not args.no_baseline, 0.0, 'mpc straight')
    turning = bench_mpc(max(300, args.ticks // 4), False, 0.2, 'mpc turning')
    report.update({k: v for k, v in straight.items() if k != 'counts'})
    report['mpc_counts'] = straight['counts']
    report['mpc_turning_tick_ms'] = turning['mpc_tick_ms']
    report['mpc_turning_solve_ms'] = turning['mpc_solve_ms']
    report['mpc_turning_counts'] = turning['counts']

    footsteps = footsteps_obs = None
    if not args.no_footsteps:
        footsteps = bench_footsteps(args.ticks, False, 'footsteps')
        footsteps_obs = bench_footsteps(args.ticks, True, 'footsteps + 3 obstacles')
        report['footsteps_ms'] = footsteps
        report['footsteps_obstacles_ms'] = footsteps_obs

    print(f'\n{"(ms)":<34} {"p50":>8} {"p90":>8} {"p99":>8} {"max":>8}')
    print(fmt_row('IS-MPC tick (build+solve)', report['mpc_tick_ms']))
    print(fmt_row('IS-MPC solve', report['mpc_solve_ms']))
    if 'baseline_mpc_solve_ms' in report:
        print(fmt_row('baseline dense 332 solve', report['baseline_mpc_solve_ms']))
        print(fmt_row('baseline dense 332 build+solve', report['baseline_mpc_tick_ms']))
    print(fmt_row('IS-MPC tick, turning (coupled)', report['mpc_turning_tick_ms']))
    print(fmt_row('IS-MPC solve, turning (coupled)', report['mpc_turning_solve_ms']))
    if args.no_footsteps:
        print('footsteps: skipped (--no-footsteps)')
    else:
        print(fmt_row('follower footsteps', footsteps))
        print(fmt_row('follower footsteps, 3 obstacles', footsteps_obs))
    if 'baseline_mpc_solve_ms' in report:
        b, m = report['baseline_mpc_solve_ms'], report['mpc_solve_ms']
        bt, mt = report['baseline_mpc_tick_ms'], report['mpc_tick_ms']
        report['speedup_solve_p50'] = b['p50'] / m['p50']
        report['speedup_tick_p50'] = bt['p50'] / mt['p50']
        print(f'\nspeed-up p50: solve {report["speedup_solve_p50"]:.1f}x, '
              f'tick (build+solve) {report["speedup_tick_p50"]:.1f}x; '
              f'p99: solve {b["p99"] / m["p99"]:.1f}x, tick {bt["p99"] / mt["p99"]:.1f}x')
        print(f'max |first ZMP IS-MPC - baseline|: {report["baseline_max_first_zmp_difference_m"]:.2e} m')
    print(f'counts straight: {straight["counts"]}; turning: {turning["counts"]}')
    if args.stack_ticks:
        stack = bench_stack(args.stack_ticks)
        report['stack_ms'] = stack
        print(f'\nwhole stack, s1 in one process, {args.stack_ticks} ticks (ms)')
        print(f'{"":<34} {"p50":>8} {"p90":>8} {"p99":>8} {"max":>8}')
        for name, st in stack.items():
            print(fmt_row(name if name != 'messages' else 'messages (one agent, one tick)', st))
        tick = stack['physics']['p50'] + sum(stack[f'{a} tick']['p50'] for a in ('leader', 'follower'))
        report['stack_period_p50_ms'] = tick
        print(f'one control period (physics + both agents), p50: {tick:.2f} ms of a 10 ms period '
              f'({10.0 / tick:.2f}x real time on one core)')
    if args.s1:
        s1 = bench_s1(args.s1)
        report['s1_three_processes'] = s1
        print(f'\ns1, three processes, lockstep: {s1["sim_time_s"]:.1f} s of sim in {s1["wall_time_s"]:.1f} s wall, '
              f'real-time factor {s1["realtime_factor"]:.2f} ({s1["end_reason"]})')
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(report, fh, indent=2)
        print(f'wrote {args.json}')
    return 0


def ros_report(args: argparse.Namespace) -> int:
    ros = bench_ros(args.ros_duration, record=args.record, realtime=args.realtime)
    mode = ('realtime' if args.realtime else 'lockstep') + (', recorded' if args.record else '')
    print(f's1, three processes ({mode}), {args.ros_duration:.0f} s: real-time factor {ros["realtime_factor"]:.2f}'
          + (f', slip {ros["realtime_slip_s"]:.3f} s' if ros['realtime_slip_s'] is not None else '')
          + f' ({ros["metrics"]["end_reason"]})')
    print(f'{"(ms)":<22} {"p50":>8} {"p99":>8}')
    for name, parts in ros['processes'].items():
        for part, st in parts.items():
            print(f'{name + " " + part[:-3]:<22} {st["p50"]:8.3f} {st["p99"]:8.3f}')
    if ros['recorded_counts']:
        print('recorded:', ', '.join(f'{t} {n}' for t, n in sorted(ros['recorded_counts'].items())))
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump({'ros': ros}, fh, indent=2)
        print(f'wrote {args.json}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
