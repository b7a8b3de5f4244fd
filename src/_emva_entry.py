"""The ``emva`` console command's entry point: Ctrl-C at any moment is one line.

The command's first seconds load ``emva`` and its dependencies (NumPy and
more); an interrupt raised inside them would end in a traceback, or worse, in
an ``ImportError`` of a half-loaded module. This module is imported first and
alone, so its first statement defers SIGINT until the command line has
loaded; an interrupt meanwhile ends the command with ``emva: interrupted``
and status 130, like an interrupt later on (``emva.cli.main``). It lives
outside the ``emva`` package because importing anything inside it runs the
package's own imports first.
"""

import signal
import sys

_pending: list[int] = []


def _defer(signum, frame):
    _pending.append(signum)


_previous = signal.signal(signal.SIGINT, _defer)


def _interrupted() -> int:
    print("emva: interrupted", file=sys.stderr)
    # the command is ending: a second Ctrl-C must not break the exit
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return 130


def main() -> int:
    """Load the command line with SIGINT deferred, then run it (-> exit status)."""
    try:
        try:
            signal.signal(signal.SIGINT, _defer)  # again, should the module be reused
            from emva.cli import main as run
        finally:
            signal.signal(signal.SIGINT, _previous)
        if _pending:
            return _interrupted()
        return run()
    except KeyboardInterrupt:  # between the restored handler and the command's own guard
        return _interrupted()
