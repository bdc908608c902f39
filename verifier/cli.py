"""Command line: a thin layer over the Python API.

``verify design|build|simulate ...`` are subcommands; ``verify PATH...`` (requirement files
or folders) is the main job. Every user error becomes one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import signal
import sys
import threading
import warnings

from .errors import InputError, ToolError

#: variables that choose OpenBLAS' thread count, in the order OpenBLAS reads them
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def single_threaded_blas(environ=os.environ, modules=sys.modules) -> bool:
    """Asks for one OpenBLAS thread when NumPy is not loaded yet and the user chose no
    thread count (returns whether it did). The tool's matrices are a few rows (the plant's
    linearisation, the LQG design) and its parallel work runs in processes; OpenBLAS' pool,
    started with NumPy, only costs there: its threads took about 50 ms of CPU at every
    start of ``verify simulate`` (a fifth of the command). Child processes (a campaign's
    Dask workers) inherit the choice."""
    if "numpy" in modules or any(v in environ for v in BLAS_THREADS):
        return False
    environ["OPENBLAS_NUM_THREADS"] = "1"
    return True


single_threaded_blas()

#: subcommand name -> module in verifier.commands exposing add_arguments(parser) and run(args)
SUBCOMMANDS = {
    "design": "Print the LTI model analysis and the LQR / Kalman / discrete LQG design.",
    "build": "Generate and compile the FMUs and the SSP of the closed loop.",
    "simulate": "Run a scenario on the FMUs and log every signal to MCAP.",
    "compare": "Compare a run's log with a baseline log within tolerances.",
    "plot": "Plot signals of a log (to a PNG, or in a window).",
    "export": "Export signals of a log to CSV.",
    "falsify": "Search a file's 'falsify:' inputs for a run that violates a requirement.",
    "tune": "Tune design inputs for the largest smallest normalised margin over files.",
    "report": "Render index.html, report.md and junit.xml again from a results.json.",
}
MAIN_JOB = "check"  # verify PATH... runs verifier.commands.check


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse exits 2 already; keep its one-line style
        self.exit(2, f"{self.prog}: error: {message}\n")


def _module(name: str):
    return importlib.import_module(f"verifier.commands.{name}")


def build_parser(command: str) -> argparse.ArgumentParser:
    """The argument parser of ``verify <command>``, or of plain ``verify`` (the main job plus
    ``--version``) when ``command`` is not a subcommand."""
    if command in SUBCOMMANDS:
        parser = _Parser(prog=f"verify {command}", description=SUBCOMMANDS[command])
        _module(command).add_arguments(parser)
    else:
        parser = _Parser(prog="verify", description=(
            "Verify requirement files (YAML) against the FMU closed loop. "
            f"Subcommands: {', '.join(SUBCOMMANDS)}."))
        from . import __version__
        parser.add_argument("-V", "--version", action="version",
                            version=f"verify (balance-verifier) {__version__}")
        _module(MAIN_JOB).add_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``verify``: runs ``argv`` (default: ``sys.argv[1:]``) and returns the exit
    status; a closed output pipe (``| head``) ends quietly with 0."""
    try:
        return _main(argv)
    except BrokenPipeError:  # output piped into e.g. head, which stopped reading
        sys.stdout = open(os.devnull, "w")
        return 0


def _main(argv: list[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help") and len(argv) == 1:
        out = sys.stdout if argv else sys.stderr  # no arguments is a usage error
        print(build_parser("").format_help(), file=out)
        print("subcommands:", file=out)
        for name, text in SUBCOMMANDS.items():
            print(f"  {name:10s} {text}", file=out)
        return 0 if argv else 2
    command = argv[0] if argv[0] in SUBCOMMANDS else ""
    parser = build_parser(command)
    args = parser.parse_args(argv[1:] if command else argv)
    module = _module(command or MAIN_JOB)
    previous = _handle_sigterm()
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            # numerical warnings (numpy, scipy, matplotlib) become one summary line at the
            # end instead of multi-line text on stderr; an error line stays alone
            warnings.simplefilter("always")
            rc = int(module.run(args) or 0)
        _print_warnings(caught)
        return rc
    except Terminated:
        print("terminated", file=sys.stderr)
        return 143
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ToolError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # a path the user gave cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        hint = ""
        if not exc.filename and exc.errno in (errno.ENOSPC, errno.EDQUOT):
            import tempfile

            hint = f" (temporary files go to {tempfile.gettempdir()}; set TMPDIR elsewhere)"
        print(f"error: {where}{exc.strerror or exc}{hint}", file=sys.stderr)
        return 2
    except Exception as exc:  # a defect of the tool: still one line, the traceback on request
        if os.environ.get("VERIFY_TRACEBACK"):
            raise
        msg = " ".join(str(exc).split())
        print(f"error: internal error ({type(exc).__name__}): {msg} "
              "(set VERIFY_TRACEBACK=1 to see where)", file=sys.stderr)
        return 2
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled as Ctrl-C: the same clean-up (temporary folders, the log closed
    with what ran), exit code 143."""


def _raise_terminated(signum, frame):
    raise Terminated()


def _handle_sigterm():
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_terminated)


def _print_warnings(caught) -> None:
    seen: dict[str, int] = {}
    for w in caught:
        text = f"{w.category.__name__}: {' '.join(str(w.message).split())}"
        seen[text] = seen.get(text, 0) + 1
    if seen:
        first, count = next(iter(seen.items()))
        more = sum(seen.values()) - 1
        print(f"warning: {first[:200]}" + (f" (and {more} more)" if more else ""),
              file=sys.stderr)


def entry() -> None:
    """The ``verify`` program (console script and ``python -m verifier.cli``): runs
    :func:`main` on ``sys.argv`` and exits with its status, without Python's teardown when
    nothing can be lost by skipping it (see :func:`exit_now`)."""
    rc = main()
    exit_now(rc)
    sys.exit(rc)


def exit_now(rc: int, *, threads=threading.active_count) -> None:
    """Ends the process with status ``rc`` right away, skipping the interpreter's teardown,
    which frees every module's objects one by one (NumPy's, fmpy's, the tool's): about 30-50 ms
    of CPU after a ``verify simulate`` run of 0.4 s. Done only when nothing can be lost by it:
    this thread is the only one (another could still be writing), and after the ``atexit``
    functions ran (they flush logging, run ``weakref.finalize`` clean-ups such as temporary
    folders, stop multiprocessing helpers) no Python file object other than stdout/stderr is
    still open for writing (a gzip, zip or zstd stream completes its file only when closed,
    which the normal exit's finalizers do). Then stdout and stderr are flushed, and the C
    library's streams too (``fflush(NULL)``: text an FMU printed is still in its buffer).
    Returns, and the caller exits normally, whenever one of these does not hold."""
    if threads() != 1:
        return
    import atexit

    atexit._run_exitfuncs()
    if _open_for_writing():
        return
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except Exception:  # a closed pipe, or no C library by that name: the normal exit reports
        return         # or flushes it as Python would
    os._exit(rc)


def _open_for_writing() -> bool:
    """True when a file object other than stdout/stderr is open for writing (or cannot say)."""
    import gc
    import io

    for obj in gc.get_objects():
        if not isinstance(obj, io.IOBase) or isinstance(obj, (io.StringIO, io.BytesIO)):
            continue  # memory streams reach no file
        try:
            if obj.closed or not obj.writable():
                continue
            fd = obj.fileno() if not isinstance(obj, io.TextIOWrapper) else obj.buffer.fileno()
        except io.UnsupportedOperation:  # e.g. a GzipFile over a file object: a real file
            return True
        except Exception:  # a broken or detached stream: leave it to the normal exit
            return True
        if fd not in (0, 1, 2):  # the standard streams (and their buffers) are flushed below
            return True
    return False


if __name__ == "__main__":
    entry()
