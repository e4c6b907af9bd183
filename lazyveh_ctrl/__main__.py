"""``python -m lazyveh_ctrl`` and the ``lazyveh-ctrl`` command: the command-line interface.

This module imports nothing heavy, so that Ctrl-C is handled from the
start: the CLI's imports (numpy at once, python-control and scipy for most
commands) take a good part of a second, and an interrupt among them ends
with one line and status 130, as one during a command does
(:func:`lazyveh_ctrl.cli.main`).
"""

import sys

#: Exit status of an interrupted run (128 + SIGINT), as :func:`lazyveh_ctrl.cli.main`'s.
EXIT_INTERRUPTED = 130


def main() -> int:
    """Run the CLI on ``sys.argv[1:]`` and return its exit status.

    The console entry point (``[project.scripts]`` in pyproject.toml) and
    ``python -m lazyveh_ctrl`` both come here.

    Returns
    -------
    int
        The status of :func:`lazyveh_ctrl.cli.main`; 130 if interrupted
        while the CLI is imported.
    """
    try:
        from .cli import main as cli_main

        status = cli_main()
    except KeyboardInterrupt:  # during the imports; cli.main handles its own
        print("lazyveh-ctrl: interrupted", file=sys.stderr)
        status = EXIT_INTERRUPTED
    if status == EXIT_INTERRUPTED:
        _forget_interrupt()
    return status


def _forget_interrupt() -> None:
    """Let the process end with the status it returns, not by the signal.

    CPython marks a ``KeyboardInterrupt`` that leaves an ``exec`` of a
    string as unhandled, even once it is caught (scipy's array-API shim
    and the dataclasses run such code on import), and ``python -m`` then
    ends the process by SIGINT (status -2) whatever it returns. Running a
    string clears the mark (``run_eval_code_obj`` in CPython's
    ``pythonrun.c``).
    """
    exec("")


if __name__ == "__main__":
    sys.exit(main())
