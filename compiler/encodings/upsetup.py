"""unified-planning set-up shared by every encoding: find UP's config file without inspect.stack().

When UP makes its first environment, its factory looks for `up.ini` in the
folders above the outermost caller's file, found with inspect.stack(), which
reads the source of every frame on the stack (0.3 s idle, 2.5 s on a loaded
machine, once per process). Walking the frame objects finds the same file
and reads nothing; `install` swaps that in before any problem is built.
"""

from __future__ import annotations

import os
import sys
from pathlib import PurePath


def config_locations() -> list[str]:
    """Where UP may find its config file: above the outermost caller's file, then in the home folder."""
    frame = sys._getframe()
    while frame.f_back is not None:
        frame = frame.f_back
    files = []
    for folder in PurePath(os.path.abspath(frame.f_code.co_filename)).parents:
        files += [os.path.join(folder, "up.ini"), os.path.join(folder, ".up.ini")]
    home = os.path.expanduser("~")
    return files + [os.path.join(home, name) for name in ("up.ini", ".up.ini", ".uprc")]


def install() -> None:
    """Make UP's factory use `config_locations` (same answer, no source reading)."""
    import unified_planning.engines.factory as factory

    factory.get_possible_config_locations = config_locations
