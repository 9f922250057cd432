"""leader_node: Leader agent: task -> footsteps -> IS-MPC -> whole-body QP.

Not implemented yet (issue #5): this entry point only parses its arguments.
"""

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog='leader_node',
        description='Leader agent: task -> footsteps -> IS-MPC -> whole-body QP.',
    )


def main(argv=None) -> int:
    build_parser().parse_args(argv)
    print('leader_node: not implemented yet (issue #5)', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
