"""Rewrite the wheel builder's paths hard-coded in the ROS wheels' exported CMake files.

The ROS 2 wheels were built under /opt/python/cp3XX-cp3XX and point their CMake config at that
interpreter's include directory and numpy headers. This rewrites them, in place, to the venv's
own paths. Idempotent: a second run finds nothing to change.

Usage: python fix_wheel_cmake_paths.py VENV
"""

import pathlib
import re
import sys
import sysconfig

import numpy


def main(argv: list[str]) -> int:
    if len(argv) != 1 or argv[0] in ('-h', '--help'):
        print(__doc__)
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    venv = pathlib.Path(argv[0])
    include = sysconfig.get_paths()['include']
    numpy_include = numpy.get_include()
    # e.g. /opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include
    numpy_pattern = re.compile(r'/opt/python/cp3\d+-cp3\d+[^";\s)]*?/site-packages/numpy/(?:_core|core)/include')
    include_pattern = re.compile(r'/opt/python/cp3\d+-cp3\d+/include/python3\.\d+')
    changed = 0
    for base in (venv / 'share', venv / 'lib' / 'cmake'):
        if not base.is_dir():
            continue
        for path in base.rglob('*.cmake'):
            text = path.read_text(errors='surrogateescape')
            if '/opt/python/' not in text:
                continue
            new = numpy_pattern.sub(numpy_include, text)
            new = include_pattern.sub(include, new)
            if new != text:
                path.write_text(new, errors='surrogateescape')
                changed += 1
    print(f'  rewrote {changed} CMake file(s) (python include {include})')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
