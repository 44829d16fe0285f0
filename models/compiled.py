"""CasADi functions compiled to C once and called through ctypes on preallocated buffers.

Calling a `casadi.Function` from Python costs tens to hundreds of microseconds however small the function
(argument conversion, the virtual machine); a control cycle cannot afford that. `compiled(f)` generates C for
f (`Function.generate`), compiles it once with the system C compiler into a shared library cached per user
under the hash of its source (`~/.cache/liftplan/compiled`, or $LIFTPLAN_CACHE), so every process and Dask
worker on the machine shares one library per function and version, and returns a `CompiledFunction` whose
call writes the inputs into fixed numpy buffers and calls the C entry point directly (a few microseconds).

Without a C compiler, or with LIFTPLAN_NO_COMPILE=1, the same casadi.Function is evaluated instead
(`UncompiledFunction`, the same interface and the same expressions, only slower).
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import re
import shutil
import subprocess
import tempfile
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import casadi as ca
import numpy as np

from liftplan.models.errors import LiftplanError

COMPILE_TIMEOUT_S = 300.0
# -O1: as fast as -O2 for these straight-line functions (the OCP's blocks solve in the same time) and
# compiled in 60 % of its time (5.4 s against 8.5 s for the OCP's blocks)
OPTIMISATION = "-O1"
# LIFTPLAN_COMPILE_OPT=-O0 trades speed for compile time: the OCP's blocks compile some 3 x faster (1.9 s
# against 6.0 s for the largest) and the solves run some 1.4 x slower: for a test suite that builds many
# variants once each (tests/conftest.py), not for plans
OPTIMISATIONS = ("-O0", "-O1", "-O2")
SHARED_FLAGS = ("-fPIC", "-shared")


def compile_flags() -> tuple[str, ...]:
    """The C compiler's flags: `OPTIMISATION`, or LIFTPLAN_COMPILE_OPT (one of `OPTIMISATIONS`), and the
    shared-library flags."""
    level = os.environ.get("LIFTPLAN_COMPILE_OPT", "") or OPTIMISATION
    if level not in OPTIMISATIONS:
        raise LiftplanError(f"LIFTPLAN_COMPILE_OPT={level!r}", key="LIFTPLAN_COMPILE_OPT",
                            valid=", ".join(OPTIMISATIONS))
    return (level, *SHARED_FLAGS)


def compilation_disabled() -> bool:
    """LIFTPLAN_NO_COMPILE set to anything but '' or '0', or no C compiler on PATH."""
    flag = os.environ.get("LIFTPLAN_NO_COMPILE", "")
    return (flag not in ("", "0")) or _compiler() is None


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


def cache_dir() -> Path:
    root = os.environ.get("LIFTPLAN_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "liftplan")
    return Path(root) / "compiled"


class UncompiledFunction:
    """The casadi.Function itself behind `CompiledFunction`'s interface: call(*inputs) -> list of 1-D arrays."""

    compiled = False

    def __init__(self, f: ca.Function):
        self.function = f

        self.inputs = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]

    def __call__(self, *inputs) -> list[np.ndarray]:
        out = self.function(*inputs)
        out = out if isinstance(out, (tuple, list)) else [out]
        return [np.asarray(o, float).ravel(order="F") for o in out]

    def evaluate(self) -> list[np.ndarray]:
        """The outputs for the inputs held in `inputs` (written there by the caller; flat and column-major,
        as the compiled function holds them)."""
        f = self.function
        return self(*(np.reshape(x, f.size_in(i), order="F") for i, x in enumerate(self.inputs)))


class CompiledFunction:
    """A shared library generated from a casadi.Function, its inputs and outputs dense column-major buffers.
    One instance per thread (the buffers are its own)."""

    compiled = True

    def __init__(self, f: ca.Function, library: Path):
        self.function, self.library = f, library
        self._lib = ctypes.CDLL(str(library))
        name = f.name()
        self._entry = getattr(self._lib, name)
        # casadi_int is long long in CasADi's generated code (the default CASADI_INT_TYPE)
        cint = ctypes.c_longlong
        self._entry.restype = ctypes.c_int
        self._entry.argtypes = [ctypes.POINTER(ctypes.POINTER(ctypes.c_double)),
                                ctypes.POINTER(ctypes.POINTER(ctypes.c_double)),
                                ctypes.POINTER(cint), ctypes.POINTER(ctypes.c_double), ctypes.c_int]
        work = getattr(self._lib, f"{name}_work")
        work.restype = ctypes.c_int
        sizes = [cint() for _ in range(4)]
        work(*[ctypes.byref(s) for s in sizes])
        n_arg, n_res, n_iw, n_w = (int(s.value) for s in sizes)
        dptr = ctypes.POINTER(ctypes.c_double)
        self.inputs = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self.outputs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i in range(f.n_in()):
            if not f.sparsity_in(i).is_dense():
                raise ValueError(f"compiled functions take dense inputs ({f.name_in(i)} is sparse)")
        self._arg = (dptr * max(n_arg, f.n_in()))(*[b.ctypes.data_as(dptr) for b in self.inputs])
        self._res = (dptr * max(n_res, f.n_out()))(*[b.ctypes.data_as(dptr) for b in self.outputs])
        self._iw = (cint * max(n_iw, 1))()
        self._w_buf = np.zeros(max(n_w, 1))
        self._w = self._w_buf.ctypes.data_as(dptr)

    def __call__(self, *inputs) -> list[np.ndarray]:
        """The outputs for these inputs; the arrays returned are this object's buffers (copy to keep them)."""
        for buf, x in zip(self.inputs, inputs):
            buf[:] = x if np.ndim(x) <= 1 else np.ravel(x, order="F")
        return self.evaluate()

    def evaluate(self) -> list[np.ndarray]:
        """The outputs for the inputs held in `inputs` (written there by the caller: a control loop writes
        only what changed)."""
        if self._entry(self._arg, self._res, self._iw, self._w, 0):
            raise RuntimeError(f"compiled function {self.function.name()} failed")
        return self.outputs


def compile_function(f: ca.Function, force: bool = False):
    """`CompiledFunction` of f from the per-user cache (compiling it on first use), or `UncompiledFunction`
    where compilation is disabled (module docstring). force: compile even when disabled by the environment
    (tests comparing both)."""
    if (compilation_disabled() and not force) or _compiler() is None:
        return UncompiledFunction(f)
    try:
        return CompiledFunction(f, library_for(f))
    except (OSError, subprocess.SubprocessError) as error:      # a broken compiler or cache
        warnings.warn(f"compiling {f.name()} failed ({type(error).__name__}); running it uncompiled (the same "
                      "results, slower)", RuntimeWarning, stacklevel=2)
        return UncompiledFunction(f)


@contextmanager
def _compile_lock(path: Path):
    """One compiler per library among all processes of the user (Dask workers starting together): an
    exclusive lock on a file beside it; the others wait (at most a compile's timeout, then go ahead) and
    find the library built. Without the lock, concurrent compilers still each write a private file and
    rename it (the same content), so waiting longer is never needed for correctness."""
    try:
        import fcntl
    except ImportError:          # not POSIX
        yield
        return
    with open(path, "a") as handle:
        deadline = time.monotonic() + COMPILE_TIMEOUT_S + 10.0
        locked = False
        while not locked:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
                locked = True
            except BlockingIOError:
                if time.monotonic() > deadline:
                    break
                time.sleep(0.05)
        try:
            yield
        finally:
            if locked:
                fcntl.flock(handle, fcntl.LOCK_UN)


def _toolchain(compiler: str) -> bytes:
    """`_toolchain_of` the compiler with today's flags."""
    return _toolchain_of(compiler, compile_flags())


@functools.lru_cache(maxsize=None)
def _toolchain_of(compiler: str, flags: tuple[str, ...]) -> bytes:
    """What else a library depends on besides its source: CasADi's version, the compiler and its version,
    the flags, the machine (a home directory shared by x86 and ARM machines keeps one library of each)."""
    try:
        version = subprocess.run([compiler, "--version"], capture_output=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        version = b""
    return b"\n".join([ca.__version__.encode(), compiler.encode(), version, " ".join(flags).encode(),
                       platform.machine().encode(), platform.system().encode()])


def _file_name(name: str) -> str:
    """A function or crane name as a file name (letters, digits, _ and -)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name)[:80] or "f"


def _remove_stale_partials(folder: Path, older_than_s: float = 3600.0) -> None:
    """Temporary files of compilers that were killed (an hour old: no compile takes that long)."""
    now = time.time()
    for partial in folder.glob(".*.tmp"):
        try:
            if now - partial.stat().st_mtime > older_than_s:
                partial.unlink()
        except OSError:
            pass


def library_for(f: ca.Function) -> Path:
    """The shared library of f (`library_of`)."""
    return library_of([f], f.name())


def library_of(functions, name: str) -> Path:
    """The shared library of these functions, compiled once per source text (hash) into the cache, by one
    process at a time (`_compile_lock`), into a private temporary file renamed into place (atomic)."""
    source = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for f in functions:
        source.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        c_file = Path(source.generate(tmp + os.sep))
        text = c_file.read_bytes()
        digest = hashlib.sha256(text + _toolchain(_compiler() or "")).hexdigest()[:20]
        folder = cache_dir()
        library = folder / f"{_file_name(name)}_{digest}.so"
        if library.exists():
            return library
        folder.mkdir(parents=True, exist_ok=True)
        with _compile_lock(folder / f".{library.name}.lock"):
            if library.exists():         # built by whoever held the lock before us
                return library
            _remove_stale_partials(folder)
            partial = folder / f".{library.name}.{os.getpid()}.{threading.get_ident()}.tmp"   # one per writer
            try:
                subprocess.run([_compiler(), *compile_flags(), str(c_file), "-o", str(partial), "-lm"],
                               check=True, capture_output=True, timeout=COMPILE_TIMEOUT_S)
                os.replace(partial, library)
            finally:
                partial.unlink(missing_ok=True)
    return library


def external_functions(functions, name: str, force: bool = False) -> list:
    """These casadi.Functions as `casadi.external` functions of one compiled library from the cache (for
    CasADi itself to call, e.g. inside a map or a solver), or the functions themselves where compilation is
    disabled or fails (module docstring)."""
    return external_function_groups([(functions, name)], force)[0]


def _size(f: ca.Function) -> int:
    """A function's instruction count (0 where CasADi has none for it)."""
    try:
        return int(f.n_instructions())
    except RuntimeError:
        return 0


def external_function_groups(groups, force: bool = False) -> list[list]:
    """`external_functions` of each (functions, name) of `groups`, one library per group, the compilers of the
    groups not yet in the cache run side by side on the machine's cores (the compiler is a subprocess: the
    threads waiting on it hold no lock), so an NLP of several families (`planner.structured_nlp`) compiles in
    about the time of its largest library rather than their sum."""
    groups = [(list(functions), name) for functions, name in groups]
    if (compilation_disabled() and not force) or _compiler() is None:
        return [functions for functions, _ in groups]

    def one(group):
        functions, name = group
        try:
            library = library_of(functions, name)
            return [ca.external(f.name(), str(library)) for f in functions], None
        except (OSError, RuntimeError, subprocess.SubprocessError) as error:   # a broken compiler or cache
            return functions, (f"compiling {name} failed ({type(error).__name__}: "
                               f"{str(error).splitlines()[0][:200]}); running it uncompiled (the same results, "
                               "slower)")

    workers = max(1, min(len(groups), os.cpu_count() or 1))
    if workers == 1:
        made = [one(group) for group in groups]
    else:
        # the largest first (their instruction counts; the compiler's time grows with them): the others fill
        # the cores beside them
        order = sorted(range(len(groups)), key=lambda i: -sum(_size(f) for f in groups[i][0]))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            done = dict(zip(order, pool.map(one, [groups[i] for i in order])))
        made = [done[i] for i in range(len(groups))]
    for _, failure in made:      # warned here, in the caller's thread, where warning filters apply
        if failure is not None:
            warnings.warn(failure, RuntimeWarning, stacklevel=3)
    return [functions for functions, _ in made]
