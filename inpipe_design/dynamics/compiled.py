"""Compiled C kernels of the closed loop's generated batch functions (docs/model.md, "Compiled kernels").

The generated module carries ``C_SOURCE`` (``codegen``: ``wall_batch``, ``motion_batch`` and ``motion_slip_batch``
as C99, the same lines and common subexpressions, one loop over the elements). On first use it is compiled with
the system C compiler (``cc``, else ``gcc``, else ``clang``; ``-O2``, no fast-math: IEEE semantics) into the
dynamics cache folder, next to the generated ``.py``, as ``model_<key>_<hash of the C source>.so`` (written to a
temporary name, then ``os.replace``: a concurrent process never loads half a file), loaded with ``ctypes`` and
reused from there by later processes. Without a compiler, with a failing compile or a read-only cache folder,
:func:`load` returns None and the model keeps the numpy code (one debug log line).
``INPIPE_COMPILED=0`` forces the numpy code.

No code is loaded from a folder another user could write (``config.paths.untrusted_reason``: the folder and the
library must be this user's and not writable by others). The compile records the library's sha256 beside it
(``<library>.sha256``); before loading, the library's bytes are read once, checked against that record and loaded
from an in-memory copy of exactly those bytes (``memfd_create`` on Linux), so an edited, replaced or truncated
library is compiled again instead (a truncated library mapped from disk would die with SIGBUS).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

from inpipe_design.config.paths import untrusted_reason

__all__ = ["ENV_VARIABLE", "CompiledKernels", "enabled", "find_compiler", "library_path", "load"]

_log = logging.getLogger(__name__)
#: ``INPIPE_COMPILED=0`` (or ``false``, ``no``, ``off``) makes the model use its numpy code.
ENV_VARIABLE = "INPIPE_COMPILED"
_FLAGS = ("-O2", "-shared", "-fPIC", "-std=c99")
_LOCK = threading.Lock()
#: Libraries loaded in this process, by path (a second model object of the same key does not load again).
_LOADED: dict[str, CompiledKernels] = {}


def enabled() -> bool:
    """Whether the compiled kernels may be used (``INPIPE_COMPILED`` unset or not ``0``/``false``/``no``/``off``).

    Returns
    -------
    bool
        False when the environment asks for the numpy code.
    """
    return os.environ.get(ENV_VARIABLE, "1").strip().lower() not in ("0", "false", "no", "off")


def find_compiler() -> str | None:
    """The C compiler on ``PATH``: ``cc``, else ``gcc``, else ``clang``; None when there is none.

    Returns
    -------
    str or None
        The compiler's path.
    """
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def library_path(key: str, source: str, folder: Path) -> Path:
    """Path of the compiled library of ``source`` for model ``key`` in ``folder``.

    Parameters
    ----------
    key : str
        The model's cache key.
    source : str
        The C source (its sha256 is in the name: another source is another file).
    folder : pathlib.Path
        The dynamics cache folder.

    Returns
    -------
    pathlib.Path
        ``folder / model_<key>_<16 hex digits>.so`` (it may not exist).
    """
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    return Path(folder) / f"model_{key}_{digest}.so"


def _compile(source: str, path: Path) -> str | None:
    """Compile ``source`` into ``path`` atomically; None on success, else why not."""
    compiler = find_compiler()
    if compiler is None:
        return "no C compiler (cc, gcc, clang) on PATH"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        work = tempfile.mkdtemp(prefix=".tmp-cc-", dir=path.parent)
    except OSError as exc:
        return f"cache folder not writable ({type(exc).__name__})"
    try:
        c_file = os.path.join(work, "kernels.c")
        so_file = os.path.join(work, "kernels.so")
        with open(c_file, "w", encoding="utf-8") as handle:
            handle.write(source)
        done = subprocess.run([compiler, *_FLAGS, "-o", so_file, c_file, "-lm"], capture_output=True, text=True,
                              timeout=600, check=False)
        if done.returncode != 0 or not os.path.isfile(so_file):
            return f"{os.path.basename(compiler)} failed ({done.returncode}): {done.stderr.strip()[:200]}"
        with open(so_file, "rb") as handle:
            digest = hashlib.sha256(handle.read()).hexdigest()
        _write_record(path, digest)
        os.replace(so_file, path)
        return None
    except (OSError, subprocess.SubprocessError) as exc:
        return f"compile failed ({type(exc).__name__}: {exc})"
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _record_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def _write_record(path: Path, digest: str) -> None:
    handle, temp = tempfile.mkstemp(prefix=".tmp-sha-", dir=path.parent)
    with os.fdopen(handle, "w", encoding="ascii") as out:
        out.write(digest + "\n")
    os.replace(temp, _record_path(path))


def _verified_bytes(path: Path) -> bytes | None:
    """The library's bytes when they match the sha256 its compile recorded; None otherwise."""
    try:
        data = path.read_bytes()
        recorded = _record_path(path).read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    return data if hashlib.sha256(data).hexdigest() == recorded else None


def _open_library(path: Path, data: bytes) -> ctypes.CDLL:
    """Load ``data`` (the verified bytes of ``path``): from an in-memory file where the system has one, so what
    runs is exactly what was checked, whatever happens to the file afterwards."""
    memfd = getattr(os, "memfd_create", None)
    if memfd is None:
        return ctypes.CDLL(str(path))
    fd = memfd(path.name, getattr(os, "MFD_CLOEXEC", 0))
    try:
        with open(fd, "wb", closefd=False) as handle:
            handle.write(data)
        return ctypes.CDLL(f"/proc/self/fd/{fd}")
    finally:
        os.close(fd)  # the mapping keeps the memory


class CompiledKernels:
    """The kernels of one compiled library, called like the generated numpy functions.

    Parameters
    ----------
    library : ctypes.CDLL
        The loaded library.
    kernels : dict
        Kernel name -> (number of array inputs, number of outputs) (the generated ``C_KERNELS``).
    n_params : int
        Number of model parameters.
    path : pathlib.Path
        Where the library is (for messages and tests).
    """

    def __init__(self, library, kernels: dict, n_params: int, path: Path):
        self.path = Path(path)
        self.kernels = dict(kernels)
        self.n_params = n_params
        self._library = library
        self._params: tuple | None = None  # (the last tuple of float parameters, its float64 array)
        self._params_per_element: tuple | None = None  # (the last per-element tuple, its shape, its array)
        self._functions = {}
        for name, (inputs, _) in self.kernels.items():
            for variant in (name, f"{name}_p"):
                function = getattr(library, variant)
                function.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * (inputs + 2)
                function.restype = None
                self._functions[variant] = function

    def __call__(self, name: str, inputs, params) -> tuple:
        """Evaluate kernel ``name`` as the generated ``name_batch`` would: ``inputs`` (floats or arrays of one
        broadcast shape), ``params`` the generated-code parameter values (floats, or arrays per element: a batch of
        designs). Returns a tuple of arrays of the broadcast shape (every entry an array, also the constant ones).
        """
        count_in, count_out = self.kernels[name]
        if len(inputs) != count_in:
            raise TypeError(f"{name} takes {count_in} inputs, got {len(inputs)}")
        # The closed loop calls this ~10^4 times per second with small batches: the common case (float64 arrays of
        # one shape, the same tuple of float parameters as the last call) skips the broadcasting and conversions.
        inputs = [v if type(v) is np.ndarray and v.dtype == np.float64 else np.asarray(v, dtype=float)
                  for v in inputs]
        cached = self._params
        if cached is not None and cached[0] is params:
            per_element, values = False, cached[1]
        elif all(type(v) is float for v in params):
            per_element, values = False, np.array(params, dtype=float)
            self._params = (params, values)  # a tuple of floats cannot change: reused while it is the same object
        else:
            per_element = any(np.ndim(v) for v in params)
            values = None if per_element else np.array([float(v) for v in params])
        shape = inputs[0].shape
        if per_element or any(v.shape != shape for v in inputs):
            shapes = [v.shape for v in inputs]
            if per_element:
                shapes += [np.shape(v) for v in params]
            shape = np.broadcast_shapes(*shapes)
        n = 1
        for size in shape:
            n *= size
        arrays = [np.ascontiguousarray(v if v.shape == shape else np.broadcast_to(v, shape)).reshape(n)
                  for v in inputs]
        if per_element:
            # A batch of designs: the same parameter tuple (the stacked setup's) on every call of a run, so its
            # (n_params, n) array is kept while the tuple object and the shape stay the same.
            kept = self._params_per_element
            if kept is not None and kept[0] is params and kept[1] == shape:
                values = kept[2]
            else:
                values = np.empty((self.n_params, n))
                for j, v in enumerate(params):
                    values[j] = np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(n)
                self._params_per_element = (params, shape, values)
            function = self._functions[f"{name}_p"]
        else:
            function = self._functions[name]
        if values.shape[0] != self.n_params:
            raise TypeError(f"{name} takes {self.n_params} parameters, got {values.shape[0]}")
        out = np.empty((count_out, n))
        function(n, *(a.ctypes.data for a in arrays), values.ctypes.data, out.ctypes.data)
        return tuple(out.reshape((count_out, *shape)))


def load(module, folder: Path) -> CompiledKernels | None:
    """The compiled kernels of the generated ``module``, compiled into ``folder`` on first use.

    None when they are not available: no ``C_SOURCE`` in the module, no compiler, a failing compile, a folder that
    cannot be written.

    Parameters
    ----------
    module : types.ModuleType
        The generated module (``codegen``), with ``KEY``, ``C_SOURCE``, ``C_KERNELS`` and ``N_PARAMS``.
    folder : pathlib.Path
        The dynamics cache folder (where the generated ``.py`` is).

    Returns
    -------
    CompiledKernels or None
        The loaded kernels, or None (the reason in one debug log line).
    """
    source = getattr(module, "C_SOURCE", None)
    kernels = getattr(module, "C_KERNELS", None)
    if not isinstance(source, str) or not isinstance(kernels, dict):
        _log.debug("compiled kernels unavailable: the generated module has no C source")
        return None
    path = library_path(module.KEY, source, folder)
    with _LOCK:
        if str(path) in _LOADED:
            return _LOADED[str(path)]
        reason = _trusted_folder(Path(folder))
        for attempt in range(2):  # a library that does not match its record or does not load is compiled once again
            if reason is not None:
                break
            data = _verified_bytes(path) if path.is_file() else None
            if attempt or data is None:
                reason = _compile(source, path)
                if reason is not None:
                    break
                data = _verified_bytes(path)
                if data is None:
                    reason = "the library changed while it was compiled"
                    break
            untrusted = untrusted_reason(path) or untrusted_reason(_record_path(path))
            if untrusted is not None:
                reason = f"not loaded: {untrusted}"
                break
            try:
                kernels_obj = CompiledKernels(_open_library(path, data), kernels, int(module.N_PARAMS), path)
            except (OSError, AttributeError) as exc:
                reason = f"library does not load ({type(exc).__name__})"
                if attempt == 0:
                    with contextlib.suppress(OSError):
                        path.unlink()
                continue
            _LOADED[str(path)] = kernels_obj
            return kernels_obj
        _log.debug("compiled kernels unavailable, numpy code used: %s", reason)
        return None


def _trusted_folder(folder: Path) -> str | None:
    """None when libraries may be compiled into and loaded from ``folder`` (made private when new), else why not."""
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError as exc:
        return f"cache folder not writable ({type(exc).__name__})"
    untrusted = untrusted_reason(folder)
    return None if untrusted is None else f"not used: {untrusted}"
