"""record_node: Records chosen topics to an MCAP file.

Not implemented yet (issue #7): this entry point only parses its arguments.
"""

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog='record_node',
        description='Records chosen topics to an MCAP file.',
    )


def main(argv=None) -> int:
    build_parser().parse_args(argv)
    print('record_node: not implemented yet (issue #7)', file=sys.stderr)
    return 1


if __name__ == '__main__':
    sys.exit(main())
