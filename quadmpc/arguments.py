"""The argument layer of the Python API: one set of rules for every public constructor and
method (``Vehicle``, ``AxisLimits``, ``AxisMPC``, the paths, ``Controller``,
``quadmpc.codegen.spec_of``) and every file the runtime reads.

A user value becomes a real, an integer, a vector, a flag, a choice or bytes here, or the
call raises ``ArgumentError`` (a ``ValueError``) with ``.argument``, the argument's name as
the caller spells it (``"f_min"``, ``"L"``, ``"samples"``), and ``.rule``, the rule it broke
(``"a real number"``, ``"finite"``, ``"an integer in 2..1000000"``). The rules
(docs/reliability.md, "The argument layer"):

* **real**: a Python ``int`` or ``float``, a numpy integer or floating scalar
  (``np.int64``, ``np.float32``, ...), a ``fractions.Fraction``, or a 0-d array of a real
  dtype. Refused: ``bool`` and ``numpy.bool_``, ``str`` and ``bytes``, complex (Python
  ``complex``, numpy complex scalars and arrays, even with a zero imaginary part), ``None``
  and any other object, and an int too large for a float (no ``OverflowError`` escapes).
  NaN and +-inf are refused where the argument must be finite (``inf_ok``, ``nan_ok`` open
  that where the callee refuses them itself, e.g. the C step's INVALID_INPUT). Subnormals
  and -0.0 are reals like any other.
* **integer**: a Python ``int``, a numpy integer scalar or a 0-d integer array, within
  bounds checked before anything is allocated. Refused: ``bool``, floats (``5.0`` too), text.
* **vector**: a numpy array of an integer or floating dtype, or a (nested) list or tuple of
  reals, of the expected shape. Refused: object arrays, text, complex or bool arrays, a bool
  element in a list, ragged nesting, the wrong shape; elements as for a real.
* **flag**: ``True``/``False``, ``numpy.bool_``, or the integers 0 and 1 (the C ``int``
  flags' values). Refused: ``"false"``, ``1.0``, ``None``, 2.
* **bytes**: an object of the buffer protocol (``bytes``, ``bytearray``, ``memoryview``, a
  numpy array) whose size in bytes (``memoryview(x).nbytes``) is the expected one; copied
  out whole before anything is written. ``str`` is refused.
* **alias**: an argument with a second name (``Controller``'s ``lookahead``, alias ``L``)
  takes at most one of the two (``aliased``); given both, the call is refused naming both.
  ``.argument`` is then the name the caller used, so its errors speak the caller's word.
* **files**: ``read_bounded`` reads at most ``limit + 1`` bytes from any file (regular,
  device, pipe; ``st_size`` is never trusted) and refuses a larger one naming the file.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from itertools import chain

import numpy as np

from ._argbase import DEFAULT_FILE_LIMIT, ArgumentError, read_bounded, read_text

__all__ = ["DEFAULT_FILE_LIMIT", "ArgumentError", "aliased", "boolean", "buffer", "choice",
           "integer", "mapping", "read_bounded", "read_text", "real", "show", "vector"]

_INF = math.inf


def show(value, limit: int = 60) -> str:
    """A short repr for a message (never fails: a 5,000-digit int is shown by its size)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"an int of {value.bit_length()} bits"
    try:
        text = repr(value)
    except Exception:                                   # noqa: BLE001 - any repr can fail
        text = f"<{type(value).__name__}>"
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(value) -> str:
    """What a refused value is, for the message."""
    if isinstance(value, (bool, np.bool_)):
        return " (a bool)"
    if isinstance(value, (str, bytes, bytearray)):
        return " (text)"
    if isinstance(value, (complex, np.complexfloating)):
        return " (complex)"
    if isinstance(value, np.ndarray):
        return f" (an array of dtype {value.dtype} and shape {value.shape})"
    return ""


def _not_real(argument: str, label: str, value, what: str = "a real number") -> ArgumentError:
    return ArgumentError(argument, what, f"{label} must be {what}, got {show(value)}"
                         f"{_kind(value)}")


def _too_large(argument: str, label: str, value) -> ArgumentError:
    return ArgumentError(argument, "within the float range",
                         f"{label} must be a real number within the float range "
                         f"(|x| <= 1.8e308), got {show(value)}")


def _to_float(argument: str, label: str, value) -> float:
    """float(value) for an accepted real type; ArgumentError for the rest."""
    if isinstance(value, (bool, np.bool_, str, bytes, bytearray, complex, np.complexfloating)):
        raise _not_real(argument, label, value)
    if isinstance(value, np.ndarray):
        if value.ndim == 0 and value.dtype.kind in "iuf":
            return _to_float(argument, label, value[()])
        raise _not_real(argument, label, value)
    if not isinstance(value, numbers.Real):
        raise _not_real(argument, label, value)
    try:
        x = float(value)
    except OverflowError:
        raise _too_large(argument, label, value) from None
    except (TypeError, ValueError):
        raise _not_real(argument, label, value) from None
    if x in (_INF, -_INF) and isinstance(value, np.floating) and np.isfinite(value):
        raise _too_large(argument, label, value)      # np.longdouble beyond the double range
    return x


def real(argument: str, value, *, inf_ok: bool = False, nan_ok: bool = False,
         label: str | None = None) -> float:
    """``value`` as a Python float (the rules above), or ArgumentError naming ``argument``.
    ``label`` is how the message names it (default: ``argument``, e.g. ``"Vehicle.f_min"``)."""
    t = type(value)
    if t is float:
        x = value
    elif t is int and -(1 << 1023) < value < (1 << 1023):
        x = float(value)
    else:
        x = _to_float(argument, label or argument, value)
    if x != x:
        if not nan_ok:
            raise ArgumentError(argument, "not NaN", f"{label or argument} is NaN")
    elif (x == _INF or x == -_INF) and not inf_ok:
        raise ArgumentError(argument, "finite",
                            f"{label or argument} must be finite, got {x}")
    return x


def integer(argument: str, value, *, low: int | None = None, high: int | None = None,
            label: str | None = None, what: str | None = None) -> int:
    """``value`` as a Python int in ``low..high`` (either may be None), or ArgumentError.
    The bounds are checked on the int itself: nothing of its size is allocated first."""
    label = label or argument
    if low is not None and high is not None:
        rule = what or f"an integer in {low}..{high}"
    elif low is not None:
        rule = what or f"an integer >= {low}"
    elif high is not None:
        rule = what or f"an integer <= {high}"
    else:
        rule = what or "an integer"
    v = value
    if isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "iu":
        v = v[()]
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got {show(value)}"
                                            f"{_kind(value)}")
    v = int(v)
    if (low is not None and v < low) or (high is not None and v > high):
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got {show(v)}")
    return v


def boolean(argument: str, value, *, label: str | None = None) -> bool:
    """``True``/``False``, ``numpy.bool_`` or the integers 0 and 1 as a bool; else
    ArgumentError (``"false"``, ``1.0``, ``None`` and 2 are refused, not read as truth)."""
    if value is True or value is False:
        return value
    v = value
    if isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "biu":
        v = v[()]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v in (0, 1):
        return bool(v)
    rule = "a bool (True/False, or 0/1)"
    raise ArgumentError(argument, rule, f"{label or argument} must be {rule}, got "
                                        f"{show(value)}{_kind(value)}")


def aliased(argument: str, value, alias: str, alias_value) -> tuple[str, object]:
    """The one of ``argument`` and its ``alias`` the caller gave (not None), as (the name as
    given, its value); (argument, None) when neither is. Both given: ArgumentError naming
    both (``.argument`` is ``argument``)."""
    if value is not None and alias_value is not None:
        rule = f"{argument} or its alias {alias}, not both"
        raise ArgumentError(argument, rule, f"give {rule}: got {argument}={show(value)} and "
                                            f"{alias}={show(alias_value)}")
    return (alias, alias_value) if alias_value is not None else (argument, value)


def choice(argument: str, value, options, *, label: str | None = None) -> str:
    """``value`` if it is one of the strings ``options``; else ArgumentError (an unhashable
    or non-string value too, not a TypeError)."""
    names = sorted(options)
    if isinstance(value, str) and value in names:
        return value
    rule = f"one of {names}"
    raise ArgumentError(argument, rule, f"{label or argument} must be {rule}, got "
                                        f"{show(value)}")


def mapping(argument: str, value, *, label: str | None = None, what: str = "a mapping (dict)"):
    """``value`` if it is a Mapping; else ArgumentError (a list is refused here, not by an
    AttributeError later)."""
    if isinstance(value, Mapping):
        return value
    raise ArgumentError(argument, what, f"{label or argument} must be {what}, got "
                                        f"{type(value).__name__}")


def buffer(argument: str, value, nbytes: int, *, label: str | None = None,
           what: str | None = None) -> bytes:
    """The bytes of a buffer-protocol object of exactly ``nbytes`` bytes (its size in bytes,
    ``memoryview(value).nbytes``, not its length in items), copied out whole; else
    ArgumentError."""
    label = label or argument
    rule = f"{what or 'bytes'} of {nbytes} bytes"
    if isinstance(value, str):
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got a str")
    try:
        view = memoryview(value)
    except (TypeError, ValueError, BufferError):
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got "
                                            f"{type(value).__name__}") from None
    with view:
        if "O" in view.format:               # a numpy object array: pointers, not data
            raise ArgumentError(argument, rule, f"{label} must be {rule}, got a buffer of "
                                                f"Python objects")
        if view.nbytes != nbytes:
            raise ArgumentError(argument, rule, f"{label} must be {rule}, got "
                                                f"{view.nbytes} bytes")
        try:
            return view.tobytes()
        except (TypeError, ValueError, NotImplementedError):     # exotic formats
            raise ArgumentError(argument, rule, f"{label} must be {rule}, got an "
                                                f"unreadable buffer") from None


def _has_bool(seq, depth: int = 0) -> bool:
    """Whether a (nested) list or tuple holds a bool anywhere: numpy would read it as 1.0.
    One pass per nesting level at C speed (type sets), so a 10^6-point list costs little."""
    items = seq if isinstance(seq, list) else list(seq)
    types = set(map(type, items))
    if bool in types or np.bool_ in types:
        return True
    if any(issubclass(t, np.ndarray) for t in types) and any(
            isinstance(x, np.ndarray) and x.dtype.kind == "b" for x in items):
        return True
    nested = [t for t in types if issubclass(t, (list, tuple))]
    if not nested or depth >= 32:
        return False
    if len(nested) == len(types):
        inner = list(chain.from_iterable(items))
    else:
        inner = list(chain.from_iterable(x for x in items if isinstance(x, (list, tuple))))
    return _has_bool(inner, depth + 1)


def _shape_text(shape: tuple | None) -> str:
    if shape is None:
        return "any"
    return "(" + ", ".join("n" if s == -1 else str(s) for s in shape) + \
        ("," if len(shape) == 1 else "") + ")"


def vector(argument: str, value, shape: tuple | None = (3,), *, inf_ok: bool = False,
           nan_ok: bool = False, label: str | None = None) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (-1: any length on that axis; None: any
    shape), or ArgumentError. The result may be ``value`` itself when it already is a
    float64 array of that shape: copy it before keeping it."""
    if type(value) is np.ndarray and value.dtype == np.float64 and (
            shape is None or value.shape == shape):
        arr = value                                     # the hot path of Controller.step
    else:
        arr = _as_array(argument, value, shape, label or argument)
    if not (nan_ok and inf_ok):
        ok = ~np.isinf(arr) if nan_ok else (~np.isnan(arr) if inf_ok else np.isfinite(arr))
        if not ok.all():
            rule = "free of NaN" if inf_ok else ("free of inf" if nan_ok else "finite")
            raise ArgumentError(argument, rule, f"{label or argument} must be {rule}, got "
                                                f"{show(arr)}")
    return arr


def _as_array(argument: str, value, shape: tuple | None, label: str) -> np.ndarray:
    rule = f"an array of real numbers of shape {_shape_text(shape)}"
    if isinstance(value, (str, bytes, bytearray)) or value is None:
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got {show(value)}")
    from_sequence = not isinstance(value, np.ndarray)
    if isinstance(value, (list, tuple)) and _has_bool(value):
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got a bool element in "
                                            f"{show(value)}")
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError, OverflowError) as exc:          # ragged nesting
        raise ArgumentError(argument, rule, f"{label} must be {rule}: "
                                            f"{' '.join(str(exc).split())[:80]}") from None
    kind = arr.dtype.kind
    if kind == "O" and from_sequence and arr.ndim == 0:       # a dict, an object
        raise ArgumentError(argument, rule, f"{label} must be {rule}, got {show(value)}")
    if kind == "O" and from_sequence:
        # a list holding what numpy keeps as objects (an int beyond int64, None, a
        # Fraction): each element by the rule for a real, named by its index
        if not _shape_ok(arr.shape, shape):
            raise ArgumentError(argument, rule, f"{label} must have shape "
                                                f"{_shape_text(shape)}, got {arr.shape}")
        out = np.empty(arr.shape, dtype=np.float64)
        for idx in np.ndindex(arr.shape):
            out[idx] = real(argument, arr[idx], inf_ok=True, nan_ok=True,
                            label=f"{label}[{', '.join(map(str, idx))}]")
        return out
    if kind not in "iuf":
        what = {"b": "bools", "c": "complex numbers", "U": "text", "S": "bytes",
                "O": "Python objects"}.get(kind, f"dtype {arr.dtype}")
        raise ArgumentError(argument, rule, f"{label} must hold real numbers, got {what} "
                                            f"(dtype {arr.dtype})")
    if not _shape_ok(arr.shape, shape):
        raise ArgumentError(argument, rule, f"{label} must have shape {_shape_text(shape)}, "
                                            f"got {arr.shape}")
    if kind == "f" and arr.dtype.itemsize > 8:               # long double: may not fit
        with np.errstate(over="ignore", invalid="ignore"):
            out = arr.astype(np.float64)
            if (np.isinf(out) & np.isfinite(arr)).any():
                raise ArgumentError(argument, "within the float range",
                                    f"{label} must hold real numbers within the float range "
                                    f"(|x| <= 1.8e308)")
        return out
    return arr.astype(np.float64)


def _shape_ok(got: tuple, want: tuple | None) -> bool:
    return want is None or got == want or (len(got) == len(want)
                           and all(w in (-1, g) for w, g in zip(want, got)))
