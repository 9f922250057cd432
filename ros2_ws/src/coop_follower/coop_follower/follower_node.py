"""follower_node: Follower agent: wrist forces -> admittance -> reactive footsteps -> IS-MPC -> WBC.

Not implemented yet (issue #5): this entry point only parses its arguments.
"""

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog='follower_node',
        description='Follower agent: wrist forces -> admittance -> reactive footsteps -> IS-MPC -> WBC.',
    )


def main(argv=None) -> int:
    build_parser().parse_args(argv)
    print('follower_node: not implemented yet (issue #5)', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
