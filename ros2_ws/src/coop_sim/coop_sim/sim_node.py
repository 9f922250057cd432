"""sim_node: MuJoCo simulator node (robots, object, wrist F/T sensors, lockstep clock).

Not implemented yet (issue #5): this entry point only parses its arguments.
"""

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog='sim_node',
        description='MuJoCo simulator node (robots, object, wrist F/T sensors, lockstep clock).',
    )


def main(argv=None) -> int:
    build_parser().parse_args(argv)
    print('sim_node: not implemented yet (issue #5)', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
