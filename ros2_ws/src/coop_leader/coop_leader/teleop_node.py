"""teleop_node: Keyboard teleoperation publishing geometry_msgs/Twist.

Not implemented yet (issue #7): this entry point only parses its arguments.
"""

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog='teleop_node',
        description='Keyboard teleoperation publishing geometry_msgs/Twist.',
    )


def main(argv=None) -> int:
    build_parser().parse_args(argv)
    print('teleop_node: not implemented yet (issue #7)', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
