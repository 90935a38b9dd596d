"""The ``bezbeam`` command: ``main`` and one module per subcommand.

Each subcommand module ``bezbeam.cli.NAME`` exposes ``register(subparsers)``, which
adds its parser and sets ``func(args) -> int``. The modules import only argparse at
the top (numpy, scipy and the io layer inside ``func``), so ``bezbeam --help`` is fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from typing import Any

from .. import vocabulary as V
from ..errors import USER_ERRORS, OutputError

COMMANDS = ["run", "compare", "import_cmd", "info", "convert", "render", "sweep", "serve"]

DESCRIPTION = """\
bezbeam turns CAD curves into flexible-beam dynamics: Bézier / B-spline curves
from a file become 2D shear-deformable beam elements, either ANCF nodal
coordinates (element "ancf", Omar & Shabana) or their Bézier control-net form
(element "bezier", C1 or C0 with free tangent handles). A SciPy dynamics engine
solves them; results come out as VTK time series and off-screen frames."""

EPILOG = """\
Run 'bezbeam COMMAND --help' for the options of one command.
Exit status: 0 ok, 2 bad input (one line 'bezbeam: error: FILE: WHERE: WHAT'),
3 solver failed, 4 an output file could not be written (disk full, file-size
limit, read-only, the folder in use by another run), 130 interrupted."""


class _Version(argparse.Action):
    """``--version``, looked up only when asked (importlib.metadata is slow to import)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, help="show the version and exit")

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        from .. import __version__

        print(f"bezbeam {__version__}")
        parser.exit()


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser with every subcommand of :data:`COMMANDS` registered, or
    (``only``, a module of :data:`COMMANDS`) that one: it parses a command line that
    starts with its command as the whole parser does, and its help and usage errors
    read the same, without importing and registering the others."""
    parser = argparse.ArgumentParser(
        prog="bezbeam",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action=_Version)
    subparsers = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in COMMANDS if only is None else [only]:
        importlib.import_module(f"{__name__}.{name}").register(subparsers)
    return parser


_COMMAND_MODULES = {name.removesuffix("_cmd"): name for name in COMMANDS}
"""A command's word (``import``) -> its module in :data:`COMMANDS` (``import_cmd``)."""


def _exit_status(exc: SystemExit) -> int:
    if exc.code is None:
        return V.EXIT_OK
    return exc.code if isinstance(exc.code, int) else V.EXIT_INPUT


def _error_line(exc: BaseException) -> str:
    """``FILE: WHERE: WHAT`` of a user error, on one line."""
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def _is_user_error(exc: BaseException) -> bool:
    """Bad input (a file's fault, not bezbeam's): :data:`bezbeam.errors.USER_ERRORS` or
    ``OSError``."""
    return isinstance(exc, (OSError, *USER_ERRORS))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``bezbeam`` command.

    Parameters
    ----------
    argv
        Arguments without the program name; ``None`` means ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 ok, 2 bad input or usage, 4 an output file could not be
        written, 130 interrupted (others from subcommands, e.g. 3 when a solver fails).
    """
    from ..study.interrupts import interrupts

    words = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_COMMAND_MODULES.get(words[0]) if words else None)
    try:
        args = parser.parse_args(words)
        lean_imports()
        if args.command not in SETTLED_BY_THE_COMMAND:
            settle()
        with interrupts():  # the command's work: a signal stops it where that is safe
            return int(args.func(args))
    except SystemExit as exc:  # --help, --version and usage errors (parser.error)
        return _exit_status(exc)
    except KeyboardInterrupt:
        print("bezbeam: interrupted", file=sys.stderr)
        return V.EXIT_INTERRUPTED
    except OutputError as exc:
        print(f"bezbeam: error: {_error_line(exc)}", file=sys.stderr)
        return V.EXIT_OUTPUT
    except (ValueError, OSError, RuntimeError) as exc:
        if not _is_user_error(exc):
            raise
        print(f"bezbeam: error: {_error_line(exc)}", file=sys.stderr)
        return V.EXIT_INPUT


_OWN_PROCESS = {"own": False}


UNUSED_MODULES = (
    "numpy.f2py",
    "numpy.testing",
    "numpy.ma",
    "numpy.char",
    "numpy.strings",
    "numpy.rec",
    "numpy.ctypeslib",
    "numpy.core",
    "numpy.polynomial",
    "PIL.ImageColor",
)
"""The modules that a command need not execute and whose import costs. numpy's: Fortran
wrapping and the test helpers (with unittest); masked arrays (11 ms), which bezbeam's own
code does not execute (its set operations are :mod:`bezbeam.isogeo.sets`) but
scipy.linalg's argument checks (modes, buckling) and numba's ``typeof`` of an array (the
JIT, when the ahead-of-time kernels are not there) do, when they run; numpy.polynomial
(3.5 ms), whose Gauss-Legendre rules of the orders a run uses come from a table
(:mod:`bezbeam.isogeo.gauss`), and which numba's import executes; the string, record,
ctypes and old ``numpy.core`` modules (2 ms), which no sample's run executes. Not among
them: numpy.random (SciPy uses it at import) and numpy.fft (SciPy's array-API layer
imports it). Pillow's colour names (``PIL.ImageColor``, which imports ``PIL.Image``: 11 ms
with its EXIF tags' enums): aggdraw, which draws the run's charts (:mod:`bezbeam.viz.chart`),
imports it when it is imported, to parse colour names, and the charts give it numbers."""


class _Loaded:
    """The loader of a module that a lazy package's own code imported while the import
    system was finding that same module (the package executes when the import reads its
    ``__path__``): it hands back the module already in ``sys.modules``, and keeps its
    spec, instead of executing the module a second time."""

    def __init__(self, module: Any) -> None:
        self.module = module
        self.spec = module.__spec__

    def create_module(self, spec: Any) -> Any:
        return self.module

    def exec_module(self, module: Any) -> None:
        module.__spec__ = self.spec


class _LoadedFinder:
    """``import numpy.ma.core`` as the first touch of a lazy ``numpy.ma``: the import
    system checks ``sys.modules`` for numpy.ma.core, then reads numpy.ma's ``__path__``,
    which executes numpy.ma, which imports numpy.ma.core; without this finder the import
    would then execute numpy.ma.core once more, and numpy.ma.MaskedArray would not be
    numpy.ma.core.MaskedArray."""

    def __init__(self, packages: Sequence[str]) -> None:
        self.prefixes = tuple(f"{package}." for package in packages)

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        module = sys.modules.get(name)
        if module is None or target is not None or not name.startswith(self.prefixes):
            return None
        import importlib.util

        package = hasattr(module, "__path__")
        return importlib.util.spec_from_loader(name, _Loaded(module), is_package=package)


def lean_imports() -> None:
    """In the ``bezbeam`` console command's own process (:func:`entry`), each module of
    :data:`UNUSED_MODULES` is put in place as a lazy module (:class:`importlib.util.LazyLoader`,
    the standard library's mechanism): it is executed at the first use of any of its
    attributes, as a normal import would have, and not before. It is also set as its
    package's attribute, so that ``from package import module`` finds it there without
    looking at it. SciPy's array-API layer, imported with scipy.sparse, reads every public
    attribute of numpy, and numpy imports each submodule when that attribute is read:
    numpy.f2py and numpy.testing took 0.05-0.06 s of a pendulum run of 0.3-0.5 s on this
    machine, numpy.ma, numpy.polynomial and the string, record, ctypes and ``numpy.core``
    modules another 0.02 s (README, performance). A first ``import numpy.ma.core`` (a
    submodule that the lazy package imports itself) gives the one module numpy.ma made
    (:class:`_LoadedFinder`). Called once the arguments are parsed (``bezbeam --help``
    imports no numpy); :func:`main` called from Python (tests, a served worker, a user's
    script) leaves the imports alone."""
    if not _OWN_PROCESS["own"]:
        return
    import importlib.util

    import numpy  # noqa: F401  (its submodules' parent, first)

    lazy = []
    for name in UNUSED_MODULES:
        if name in sys.modules:
            continue
        try:
            spec = importlib.util.find_spec(name)  # imports the package (numpy, PIL) if need be
        except ImportError:
            continue
        if spec is None or spec.loader is None:
            continue
        spec.loader = importlib.util.LazyLoader(spec.loader)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)  # only marks it: the code runs at first use
        package, _, child = name.rpartition(".")
        setattr(sys.modules[package], child, module)  # the package's own __getattr__ not called
        lazy.append(name)
    if lazy:
        sys.meta_path.insert(0, _LoadedFinder(lazy))


def settle() -> None:
    """The command's modules are imported: in the ``bezbeam`` console command's own
    process (:func:`entry`), every object the collector tracks so far goes into its
    permanent generation (:func:`gc.freeze`), and the collector, off since
    :func:`own_process`, runs again. Those objects (the modules of numpy, SciPy and
    bezbeam: some 10^5) live as long as the process, and the cyclic collector would
    otherwise walk them in every full collection of the run and once more while the
    interpreter shuts down: 0.05-0.07 s of a pendulum run of 0.5 s on this machine
    (README, performance). Off during the imports, it skips the 65 young and 6 middle
    collections that the imports of a pendulum run triggered (9-14 ms; the imports leave
    no cycles worth collecting). :func:`main` called from Python (tests, a served
    worker) leaves the collector alone: there the process is not the command's."""
    if _OWN_PROCESS["own"]:
        import gc

        gc.freeze()
        gc.enable()


SETTLED_BY_THE_COMMAND = frozenset({"run"})
"""The commands whose work calls :func:`settle` itself, once its modules are imported;
:func:`main` settles the others before their work, so that the collector runs in every
command's work."""


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")
"""The variables by which OpenBLAS (numpy's and SciPy's) takes its number of threads."""


def one_blas_thread() -> None:
    """In the ``bezbeam`` console command's own process (:func:`entry`), before numpy is
    imported: OpenBLAS with one thread (``OPENBLAS_NUM_THREADS=1``) unless the user set one
    of :data:`BLAS_THREADS`. No solver of bezbeam gains from BLAS threads: the compiled
    engine's kernels and SuperLU do not use them, and dense eigenproblems stop at 400
    unknowns (modes, buckling). Starting OpenBLAS's thread pool cost numpy's import
    0.04-0.06 s on this 2-core machine under load, and every output of the samples is the
    same byte for byte with one thread (README, performance). Child processes (sweep
    workers) inherit it, so parallel cases do not oversubscribe the cores."""
    if not any(name in os.environ for name in BLAS_THREADS):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"


def own_process() -> None:
    """This process is the ``bezbeam`` console command's own (:func:`entry`; a benchmark
    that times a run as the command does calls it too): :func:`one_blas_thread`, then
    :func:`lean_imports` (once the arguments are parsed) and :func:`settle` act, and the
    cyclic collector is off until :func:`settle`."""
    import gc

    one_blas_thread()
    _OWN_PROCESS["own"] = True
    gc.disable()


def entry() -> None:
    """The ``bezbeam`` console command: :func:`main`, with SIGINT and SIGTERM handled from
    its first line to the process's end (:mod:`bezbeam.study.interrupts`): held while the
    command starts, raised inside its work only where that is safe (never inside an
    import, a compiler's callback or a finaliser), dropped once a run's files are final
    and while the command reports its outcome and the interpreter shuts down. With a warm
    server running (``bezbeam serve``), the command runs there (:mod:`.client`), a signal
    held until then passed on to it."""
    own_process()  # first: nothing has imported numpy yet
    from ..study import interrupts
    from .client import delegate

    interrupts.install()
    served = delegate(sys.argv[1:])  # with a warm server (bezbeam serve), the command runs there
    if served is not None:
        sys.exit(served)
    status = main()
    interrupts.ignore()
    leave(status)


def flush_streams() -> bool:
    """Flush stdout and stderr; whether both could be (not a pipe its reader closed, nor
    a closed stream)."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        return False
    return True


def leave(status: int) -> None:
    """End the console command's process with ``status``, its work done: stdout and
    stderr flushed, the functions registered with :mod:`atexit` run (as at the
    interpreter's shutdown: logging's, a coverage tool's), then :func:`os._exit`. The
    interpreter's shutdown would next tear down every module of numpy, SciPy and
    bezbeam object by object, which no file of the command needs: 7-9 ms of every
    ``bezbeam`` process on this machine (README, performance). The normal shutdown
    (:func:`sys.exit`) when a thread other than a daemon still runs (its work is waited
    for) or the streams cannot be flushed (Python reports that as it always does)."""
    import atexit
    import threading

    settle()  # whichever way: the last collections skip the objects of the command
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon]
    if not others and flush_streams():
        atexit._run_exitfuncs()  # CPython's own, the function its shutdown calls
        flush_streams()  # what the atexit functions wrote
        os._exit(status)
    sys.exit(status)
