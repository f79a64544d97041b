"""A data-only encoding of step results for the step cache: JSON for the structure, numpy arrays in an ``.npz``.

Reading an entry never runs code from it: ``numpy.load(allow_pickle=False)`` reads plain arrays, ``json`` plain
values, and the only objects built are the package's own dataclasses (named by module and class, looked up in the
package's library layers, filled field by field without calling their ``__init__``), numpy arrays and scalars and
pandas frames. A value of any other type (a function, a generated model) cannot be encoded: the payload is then
not cached and the step runs again when a later step needs it.
"""

from __future__ import annotations

import dataclasses
import importlib
import io
import json
import math
from typing import Any

import numpy as np

__all__ = ["Unencodable", "encode", "decode", "dumps", "loads"]

#: Packages whose dataclasses may be rebuilt from an entry (library layers; never the command line).
_MODULES = ("inpipe_design.calc.", "inpipe_design.control.", "inpipe_design.dynamics.", "inpipe_design.pipeline.",
            "inpipe_design.verify.", "inpipe_design.sim.", "inpipe_design.config.")
_MAX_DEPTH = 60
_STRUCTURE = "structure"


class Unencodable(TypeError):
    """A value the data-only encoding cannot hold (the caller does not cache it)."""


class _Writer:
    def __init__(self) -> None:
        self.arrays: list[np.ndarray] = []

    def array(self, value: np.ndarray) -> dict:
        if value.dtype.hasobject or value.dtype.kind == "V":
            raise Unencodable(f"an array of dtype {value.dtype}")
        self.arrays.append(np.asarray(value, order="C"))  # not ascontiguousarray: it makes a 0-d array 1-d
        return {"$a": len(self.arrays) - 1}

    def encode(self, value: Any, depth: int = 0) -> Any:
        if depth > _MAX_DEPTH:
            raise Unencodable("nested too deeply (a cycle?)")
        deeper = depth + 1
        if isinstance(value, np.generic):  # before float: numpy.float64 is a float, and stays a numpy.float64
            if value.dtype.hasobject:
                raise Unencodable("a numpy object scalar")
            return {"$s": self.array(np.asarray(value))["$a"]}
        if value is None or isinstance(value, bool | str):
            return value
        if isinstance(value, int):
            return value
        if isinstance(value, float):
            return value if math.isfinite(value) else {"$f": repr(value)}
        if isinstance(value, complex):
            return {"$c": [self.encode(value.real), self.encode(value.imag)]}
        if isinstance(value, bytes):
            return {"$b": self.array(np.frombuffer(value, dtype=np.uint8))["$a"]}
        if isinstance(value, list):
            return [self.encode(v, deeper) for v in value]
        if isinstance(value, tuple):
            return {"$t": [self.encode(v, deeper) for v in value]}
        if isinstance(value, dict):
            return {"$d": [[self.encode(k, deeper), self.encode(v, deeper)] for k, v in value.items()]}
        if isinstance(value, np.ndarray):
            return self.array(value)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            cls = type(value)
            if not cls.__module__.startswith(_MODULES):
                raise Unencodable(f"a {cls.__module__}.{cls.__qualname__}")
            fields = {f.name: self.encode(getattr(value, f.name), deeper) for f in dataclasses.fields(value)}
            return {"$dc": f"{cls.__module__}:{cls.__qualname__}", "f": fields}
        model = _pydantic_model(value)
        if model is not None:
            cls = type(value)
            if not cls.__module__.startswith(_MODULES):
                raise Unencodable(f"a {cls.__module__}.{cls.__qualname__}")
            fields = {name: self.encode(getattr(value, name), deeper) for name in cls.model_fields}
            return {"$pm": f"{cls.__module__}:{cls.__qualname__}", "f": fields}
        pandas = _pandas_if_loaded()
        if pandas is not None and isinstance(value, pandas.DataFrame):
            return self.frame(value, deeper)
        raise Unencodable(f"a {type(value).__module__}.{type(value).__qualname__}")

    def frame(self, frame: Any, depth: int) -> dict:
        import pandas as pd

        index = frame.index
        if isinstance(index, pd.RangeIndex):
            shown_index: Any = {"range": [index.start, index.stop, index.step]}
        else:
            numeric = isinstance(index.dtype, np.dtype) and index.dtype.kind in "biufc"
            shown_index = {"values": self.encode(index.to_numpy() if numeric else index.tolist(), depth)}
        columns = []
        for name in frame.columns:
            column = frame[name]
            if not isinstance(column, pd.Series):
                raise Unencodable("a frame with repeated column names")
            if isinstance(column.dtype, np.dtype) and column.dtype.kind in "biufc":
                data = self.array(column.to_numpy())
            else:
                data = {"$o": self.encode(column.tolist(), depth), "dtype": str(column.dtype)}
            columns.append([self.encode(name, depth), data])
        return {"$df": columns, "index": shown_index}


def _pydantic_model(value: Any) -> Any:
    import sys

    pydantic = sys.modules.get("pydantic")
    return value if pydantic is not None and isinstance(value, pydantic.BaseModel) else None


def _pandas_if_loaded():
    import sys

    return sys.modules.get("pandas")


class _Reader:
    def __init__(self, arrays: dict[str, np.ndarray]):
        self.arrays = arrays

    def array(self, index: Any) -> np.ndarray:
        if not isinstance(index, int) or f"a{index}" not in self.arrays:
            raise ValueError("an entry names an array it does not hold")
        return self.arrays[f"a{index}"]

    def decode(self, value: Any, depth: int = 0) -> Any:
        if depth > _MAX_DEPTH:
            raise ValueError("nested too deeply")
        deeper = depth + 1
        if value is None or isinstance(value, bool | str | int | float):
            return value
        if isinstance(value, list):
            return [self.decode(v, deeper) for v in value]
        if not isinstance(value, dict) or len(value) not in (1, 2):
            raise ValueError("not an encoded value")
        if "$f" in value:
            text = value["$f"]
            if text not in ("nan", "inf", "-inf"):
                raise ValueError("not a float")
            return float(text)
        if "$c" in value:
            real, imag = (self.decode(v, deeper) for v in value["$c"])
            return complex(real, imag)
        if "$b" in value:
            return self.array(value["$b"]).tobytes()
        if "$t" in value:
            return tuple(self.decode(v, deeper) for v in value["$t"])
        if "$d" in value:
            return {_hashable(self.decode(k, deeper)): self.decode(v, deeper) for k, v in value["$d"]}
        if "$a" in value:
            return self.array(value["$a"])
        if "$s" in value:
            return self.array(value["$s"])[()]
        if "$dc" in value:
            return self.dataclass(value["$dc"], value.get("f"), deeper)
        if "$pm" in value:
            return self.model(value["$pm"], value.get("f"), deeper)
        if "$df" in value:
            return self.frame(value, deeper)
        raise ValueError("not an encoded value")

    @staticmethod
    def _class(name: Any, fields: Any) -> Any:
        if not isinstance(name, str) or ":" not in name or not isinstance(fields, dict):
            raise ValueError("not an encoded object")
        module_name, qualname = name.split(":", 1)
        if not module_name.startswith(_MODULES):
            raise ValueError(f"{module_name} is not a module whose objects an entry may hold")
        cls: Any = importlib.import_module(module_name)
        for part in qualname.split("."):
            cls = getattr(cls, part)
        if not isinstance(cls, type) or not cls.__module__.startswith(_MODULES):  # not one reached through imports
            raise ValueError(f"{name} is not a class of the package's library layers")
        return cls

    def model(self, name: Any, fields: Any, depth: int) -> Any:
        cls = self._class(name, fields)
        import pydantic

        if not issubclass(cls, pydantic.BaseModel) or set(fields) != set(cls.model_fields):
            raise ValueError(f"{name} is not this pydantic model")
        # model_construct: the values were validated when the object was made; none of its validators run here
        return cls.model_construct(**{key: self.decode(item, depth) for key, item in fields.items()})

    def dataclass(self, name: Any, fields: Any, depth: int) -> Any:
        cls = self._class(name, fields)
        if not dataclasses.is_dataclass(cls):
            raise ValueError(f"{name} is not a dataclass")
        declared = {f.name for f in dataclasses.fields(cls)}
        if set(fields) != declared:
            raise ValueError(f"{name}: the fields differ from the class's")
        instance = object.__new__(cls)
        for key, item in fields.items():
            object.__setattr__(instance, key, self.decode(item, depth))  # frozen dataclasses too
        return instance

    def frame(self, value: dict, depth: int) -> Any:
        import pandas as pd

        index_spec = value.get("index") or {}
        if "range" in index_spec:
            index = pd.RangeIndex(*index_spec["range"])
        else:
            index = pd.Index(self.decode(index_spec.get("values", []), depth))
        names, columns = [], {}
        for position, (name, column) in enumerate(value["$df"]):
            names.append(_hashable(self.decode(name, depth)))
            if "$a" in column:
                columns[position] = pd.Series(self.array(column["$a"]), index=index, copy=False)
            else:
                columns[position] = pd.Series(self.decode(column["$o"], depth), index=index,
                                              dtype=column.get("dtype", "object"))
        frame = pd.DataFrame(columns, index=index)
        frame.columns = names
        return frame


def _hashable(key: Any) -> Any:
    if isinstance(key, list):
        return tuple(_hashable(k) for k in key)
    return key


def encode(value: Any) -> tuple[Any, list[np.ndarray]]:
    """``value`` as a JSON-able tree and the arrays it refers to; :class:`Unencodable` when it holds other types."""
    writer = _Writer()
    return writer.encode(value), writer.arrays


def decode(tree: Any, arrays: dict[str, np.ndarray]) -> Any:
    """The value :func:`encode` encoded; ValueError (or KeyError, AttributeError) for anything else."""
    return _Reader(arrays).decode(tree)


def dumps(value: Any) -> bytes:
    """One ``.npz`` archive (no pickles): the JSON structure as bytes, then the arrays."""
    tree, arrays = encode(value)
    text = json.dumps(tree, allow_nan=False, separators=(",", ":")).encode("utf-8")
    buffer = io.BytesIO()
    np.savez(buffer, **{_STRUCTURE: np.frombuffer(text, dtype=np.uint8)},
             **{f"a{i}": array for i, array in enumerate(arrays)})
    return buffer.getvalue()


def loads(data: bytes) -> Any:
    """The value of :func:`dumps`; never unpickles (``allow_pickle=False``)."""
    with np.load(io.BytesIO(data), allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    structure = arrays.pop(_STRUCTURE, None)
    if structure is None or structure.dtype != np.uint8:
        raise ValueError("not a step-cache archive")
    return decode(json.loads(structure.tobytes().decode("utf-8")), arrays)
