"""Ahead-of-time compiled kernels: the compiled engine without numba at run time.

numba's JIT costs a run most of its memory: importing numba (and with it llvmlite's LLVM
library) adds about 70 MB of resident memory, and loading even one cached kernel another
60 MB (numba's typing and target contexts, LLVM's JIT linker), whatever the kernel's size
(benchmarks/time_to_result.py ``--only memory``). The kernels a run calls from Python
(:data:`PARTS`) can instead be compiled ahead of time by ``numba.pycc`` into ordinary
CPython extension modules, which need only NumPy when they are loaded (under 1 MB).

- :func:`compile_part` (at installation: ``python -m bezbeam.study.warm``, which takes
  the signatures from the JIT's warm-up) writes them into ``cache_dir()/aot``, named by
  :func:`key`: a hash of the kernels' sources (``kernels.py`` and the files it compiles
  from), of Python's, NumPy's and numba's versions and of this machine's CPU (the
  extensions are compiled for the host CPU, as numba's JIT compiles: the same machine
  code, the same round-off). An edit of a kernel or an upgrade changes the key: the
  stale extension is not loaded and the JIT runs as before.
- :func:`load` finds the extensions of the current key (``None`` if any is missing or
  ``BEZBEAM_AOT=0``). :mod:`.kernels` then defines its kernels as :class:`Deferred`
  objects: a call whose arguments have exactly the types of an exported signature runs
  the extension; any other call first compiles the whole module with numba's JIT
  (:func:`jit`), as if there were no extension.

The types are checked in Python before every call (:func:`describe`; the extension's
own argument conversion does not check them: an array of another layout or dtype would
be read as if it had the compiled one), or once for a series of calls with arguments of
the same types (:func:`resolve`: the strain energies of a run's states).
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import platform
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path
from typing import Any

from . import cache_dir

AOT_ENV = "BEZBEAM_AOT"
"""``BEZBEAM_AOT=0``: neither build nor load ahead-of-time kernels (numba's JIT only)."""

PARTS = {"beam": ("ga_run", "structural_forces", "ldl_band", "ldl_solve"), "bodies": ("ga_run_bodies",)}
"""The extensions and the kernels each exports (with every signature the warm-up saw;
``ldl_band``, ``ldl_solve``: the consistent initial acceleration, ``CompiledEngine.solve_mass``).
One extension per entry kernel: numba.pycc types the second closure of the same code
(``ga_run_bodies`` after ``ga_run``) wrongly when both are in one build."""

HERE = Path(__file__).resolve().parent
SOURCES = (HERE / "kernels.py", HERE.parent / "alpha.py", HERE.parents[1] / "loads.py", HERE / "aot.py")
"""The files whose code the extensions contain (or whose layout of arguments they assume)."""


def enabled() -> bool:
    """Whether ahead-of-time kernels may be built and loaded (``BEZBEAM_AOT`` is not 0)."""
    return os.environ.get(AOT_ENV, "1").strip() != "0"


def _cpu() -> str:
    """The processor's model and feature flags (``/proc/cpuinfo``; elsewhere the machine)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            lines = [
                line for line in f.read(1 << 16).splitlines() if line.startswith(("model name", "flags"))
            ]
        return "\n".join(lines[:2])
    except OSError:
        return platform.machine() + platform.processor()


def _numba_release() -> bytes:
    """The installed numba's version file (its release and revision), read without
    importing numba or importlib.metadata (that one costs a run 13 ms: email, zipfile)."""
    spec = importlib.util.find_spec("numba")
    if spec is None or spec.origin is None:  # pragma: no cover - a dependency
        return b"?"
    try:
        return (Path(spec.origin).parent / "_version.py").read_bytes()
    except OSError:  # pragma: no cover - a numba without versioneer's file
        return spec.origin.encode()


def key() -> str:
    """The hash that names the extensions of these sources on this machine."""
    import numpy

    h = hashlib.sha256()
    for path in SOURCES:
        h.update(path.read_bytes())
    h.update(_numba_release())
    h.update(f"{sys.version}|{numpy.__version__}|{platform.machine()}|{_cpu()}".encode())
    return h.hexdigest()[:24]


def folder() -> Path:
    """Where the extensions live: ``cache_dir()/aot``."""
    return cache_dir() / "aot"


def module_name(part: str, digest: str) -> str:
    return f"bezbeam_kernels_{part}_{digest}"


Exported = dict[str, list[tuple[Callable[..., Any], Any]]]
"""Kernel name -> ``(function, argument description)`` per exported signature."""


def load() -> Exported | None:
    """The exported kernels of the current :func:`key`, or ``None`` (then the JIT runs)."""
    if not enabled():
        return None
    digest, where = key(), folder()
    exported: Exported = {}
    for part in PARTS:
        name = module_name(part, digest)
        path, described = where / (name + EXTENSION_SUFFIXES[0]), where / (name + ".json")
        if not (path.is_file() and described.is_file()):
            return None
        try:
            signatures = _tuples(json.loads(described.read_text()))
            spec = importlib.util.spec_from_file_location(name, path)
            if spec is None or spec.loader is None:
                return None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        except (OSError, ImportError, ValueError):
            return None
        for kernel, descriptions in signatures.items():
            exported[kernel] = [(getattr(module, f"{kernel}_{i}"), d) for i, d in enumerate(descriptions)]
    return exported


def _tuples(x: Any) -> Any:
    """JSON's lists back to the tuples of :func:`describe` (an array's dtype a NumPy dtype)."""
    import numpy as np

    if isinstance(x, dict):
        return {k: [_tuples(v) for v in vs] for k, vs in x.items()}
    if isinstance(x, list) and x[:1] == ["array"]:
        return ("array", np.dtype(x[1]), *x[2:])
    return tuple(_tuples(v) for v in x) if isinstance(x, list) else x


# -- the types of arguments, in Python and as numba sees them ------------------------------


def describe(x: Any) -> Any:
    """The type of an argument as numba's ``typeof`` would give it, in plain tuples
    (NumPy only): arrays by dtype, dimensions, layout, writability and alignment (the
    dtype as the object: NumPy's built-in ones are singletons, compared by identity)."""
    import numpy as np

    if isinstance(x, np.ndarray):
        f = x.flags
        layout = "C" if f.c_contiguous else "F" if f.f_contiguous else "A"
        return ("array", x.dtype, x.ndim, layout, f.writeable, f.aligned)
    if isinstance(x, (bool, np.bool_)):
        return ("bool",)
    if isinstance(x, int) and -(2**63) <= x < 2**63:
        return ("int", "<i8")
    if isinstance(x, np.integer):
        return ("int", x.dtype.str)
    if isinstance(x, float):
        return ("float", "<f8")
    if isinstance(x, np.floating):
        return ("float", x.dtype.str)
    if isinstance(x, tuple):
        items = tuple(describe(v) for v in x)
        return ("named", type(x).__qualname__, items) if hasattr(x, "_fields") else ("tuple", items)
    return ("python", type(x).__qualname__)


def describe_type(t: Any) -> Any:
    """:func:`describe` of a numba type (at build time; imports numba)."""
    from numba.core import types
    from numba.np.numpy_support import as_dtype

    if isinstance(t, types.Array):
        return ("array", as_dtype(t.dtype), t.ndim, t.layout, bool(t.mutable), bool(t.aligned))
    if isinstance(t, types.Boolean):
        return ("bool",)
    if isinstance(t, types.Integer):
        return ("int", as_dtype(t).str)
    if isinstance(t, types.Float):
        return ("float", as_dtype(t).str)
    if isinstance(t, types.BaseNamedTuple):
        cls, items = t.instance_class, t.types  # type: ignore[attr-defined]
        return ("named", cls.__qualname__, tuple(describe_type(v) for v in items))
    if isinstance(t, types.BaseTuple):
        return ("tuple", tuple(describe_type(v) for v in t.types))  # type: ignore[attr-defined]
    return ("numba", str(t))  # never equal to a describe(): such a call runs on the JIT


# -- the kernels as kernels.py defines them when extensions are loaded ---------------------


class Deferred:
    """A kernel of :mod:`.kernels` while the extensions serve: :meth:`__call__` runs the
    exported function whose signature fits the arguments, or else compiles the module
    with numba (:func:`jit`) and calls the JIT's dispatcher."""

    def __init__(self, func: Callable[..., Any], options: dict[str, Any]) -> None:
        self.py_func, self.options = func, options
        self.name = func.__name__
        self.namespace: dict[str, Any] | None = None
        self.exported: list[tuple[Callable[..., Any], Any]] = []
        self._last: list[tuple[Any, Any]] = []  # per argument: the last one and its description

    def _described(self, args: tuple[Any, ...]) -> tuple[Any, ...]:
        """The arguments' descriptions; an argument that is the very object of the last
        call (an engine's fixed tuples of arrays) is not described again."""
        last = self._last
        if len(last) != len(args):
            last[:] = [(None, None)] * len(args)
        out = []
        for i, a in enumerate(args):
            seen, described = last[i]
            if seen is not a or not isinstance(a, tuple):  # a tuple's items are fixed
                described = describe(a)
                last[i] = (a, described) if isinstance(a, tuple) else (None, None)
            out.append(described)
        return tuple(out)

    def __call__(self, *args: Any) -> Any:
        return self.resolve(*args)(*args)

    def resolve(self, *args: Any) -> Callable[..., Any]:
        """The function a call with ``args`` runs: the exported one of their types, else
        the JIT's dispatcher (compiling the module). For a caller that makes many calls
        with arguments of these very types (e.g. the rows of one array): checked once."""
        if self.exported:
            described = self._described(args)
            for function, expected in self.exported:
                if described == expected:
                    return function
        assert self.namespace is not None, f"{self.name}: not bound to its module"
        return jit(self.namespace)[self.name]


def resolve(kernel: Any, *args: Any) -> Callable[..., Any]:
    """The function a call of ``kernel`` (a :class:`Deferred` or numba's dispatcher) with
    ``args`` runs: :meth:`Deferred.resolve`, or the dispatcher itself."""
    return kernel.resolve(*args) if isinstance(kernel, Deferred) else kernel


def deferred_njit(*args: Any, **options: Any) -> Any:
    """``numba.njit``'s two forms (``@njit``, ``@njit(**options)``), making
    :class:`Deferred` kernels instead of compiling."""
    if args and callable(args[0]):
        return Deferred(args[0], {})
    return lambda func: Deferred(func, options)


def bind(namespace: dict[str, Any], exported: Exported) -> None:
    """Give every :class:`Deferred` of the module ``namespace`` its global name, the
    module, and its exported functions."""
    for name, value in list(namespace.items()):
        if isinstance(value, Deferred):
            value.name, value.namespace = name, namespace
            value.exported = exported.get(name, [])


def jit(namespace: dict[str, Any]) -> dict[str, Any]:
    """Replace every :class:`Deferred` of the module ``namespace`` by numba's JIT
    dispatcher of its function (once; the kernels call each other through the module's
    globals, so the JIT compiles them together as without extensions)."""
    if any(isinstance(v, Deferred) for v in namespace.values()):
        if "numba" not in sys.modules:  # numba reads its cache directory when it is imported
            os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
        from numba import njit

        deferred = [(name, value) for name, value in namespace.items() if isinstance(value, Deferred)]
        dispatchers = {id(value): njit(**value.options)(value.py_func) for _, value in deferred}
        for name, value in deferred:
            namespace[name] = dispatchers[id(value)]
        for _, value in deferred:  # a function with globals of its own (kernels._entry_kernel's copy)
            own = value.py_func.__globals__
            if own is not namespace:
                for name, kernel in list(own.items()):
                    if isinstance(kernel, Deferred) and id(kernel) in dispatchers:
                        own[name] = dispatchers[id(kernel)]
    return namespace


# -- the build (numba.pycc), at installation ---------------------------------------------


@contextmanager
def _release_gil(functions: set[int]) -> Iterator[None]:
    """While numba.pycc compiles: the extension's wrapper of every function whose ``id``
    is in ``functions`` (those the JIT compiles with ``nogil=True``) releases the GIL
    during the call, as the JIT's does. numba.pycc gives its exports one ``Flags()`` of
    its own, without ``release_gil`` (``ModuleCompiler._cull_exports``); the flag is set
    per export in its call of ``compile_extra``. It changes the wrapper only (the
    CPython one: ``numba.core.callwrapper``), not the compiled function."""
    import numba.pycc.compiler as pycc

    original = pycc.compile_extra

    def compile_extra(typingctx: Any, targetctx: Any, func: Any, *args: Any, **kwargs: Any) -> Any:
        flags = args[2]  # (args, return type, flags)
        flags.release_gil = id(func) in functions
        return original(typingctx, targetctx, func, *args, **kwargs)

    pycc.compile_extra = compile_extra
    try:
        yield
    finally:
        pycc.compile_extra = original


def compile_part(part: str, dispatchers: dict[str, Any], digest: str | None = None) -> Path:
    """Compile the kernels of ``PARTS[part]`` (numba's JIT dispatchers, by name, with the
    signatures they have compiled) into ``folder()``; the extension's path. Replaces
    the extensions of other keys."""
    import shutil
    import tempfile

    from numba.pycc import CC

    digest = digest or key()
    name = module_name(part, digest)
    where = folder()
    where.mkdir(parents=True, exist_ok=True)
    described: dict[str, list[Any]] = {}
    with tempfile.TemporaryDirectory(prefix="bezbeam-aot-", dir=where) as tmp:
        cc = CC(name)
        cc.output_dir = tmp
        cc.target_cpu = "host"  # numba's JIT compiles for the host CPU: the same code
        cc.verbose = False
        for kernel in PARTS[part]:
            d = dispatchers[kernel]
            for i, signature in enumerate(d.nopython_signatures):
                cc.export(f"{kernel}_{i}", signature)(d.py_func)
                described.setdefault(kernel, []).append(tuple(describe_type(a) for a in signature.args))
        if not described:
            raise RuntimeError(f"{part}: no signature compiled yet (run the warm-up first)")
        releasing = {
            id(dispatchers[k].py_func) for k in PARTS[part] if dispatchers[k].targetoptions.get("nogil")
        }
        with _release_gil(releasing):
            cc.compile()
        built = next(Path(tmp).glob(name + "*"))
        target = where / (name + EXTENSION_SUFFIXES[0])
        os.replace(built, target)
        (where / (name + ".json.tmp")).write_text(json.dumps(described, default=lambda dtype: dtype.str))
        os.replace(where / (name + ".json.tmp"), where / (name + ".json"))
    for old in where.glob(f"bezbeam_kernels_{part}_*"):
        if not old.name.startswith(name):
            old.unlink(missing_ok=True)
    shutil.rmtree(Path(tmp), ignore_errors=True)
    return target
