"""replay_node: Replays an MCAP recording with its original timing and /clock.

Not implemented yet (issue #7): this entry point only parses its arguments.
"""

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog='replay_node',
        description='Replays an MCAP recording with its original timing and /clock.',
    )


def main(argv=None) -> int:
    build_parser().parse_args(argv)
    print('replay_node: not implemented yet (issue #7)', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
