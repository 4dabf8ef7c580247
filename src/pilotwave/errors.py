"""The one exception type users see for bad input."""

from __future__ import annotations

import math

import numpy as np


class ParameterError(ValueError):
    """Invalid input. The message names the parameter and the allowed range.

    The CLI turns it into a one-line message on stderr and exit code 2.
    """

    def __init__(self, name: str, value: object, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        if value is None:
            super().__init__(f"{name} {allowed}")
        else:
            super().__init__(f"{name} = {value!r} is invalid: {allowed}")


# Python's float() and int() take True and "10"; as parameters they are mistakes, not numbers
NOT_NUMBERS = (bool, np.bool_, str, bytes)


def check_finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a finite number (a bool or a string
    is not a number here, though Python's ``float`` would take ``True`` or ``"10"``)."""
    if isinstance(value, NOT_NUMBERS):
        raise ParameterError(name, value, "must be a finite number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "must be a finite number") from None
    if not math.isfinite(v):
        raise ParameterError(name, value, "must be a finite number")
    return v


def check_range(name: str, value: float, *, gt: float | None = None, ge: float | None = None,
                le: float | None = None) -> float:
    """Finite-number check plus the bounds given; the message states them."""
    v = check_finite(name, value)
    if gt is not None and not v > gt:
        raise ParameterError(name, value, f"must be > {gt:g}")
    if ge is not None and not v >= ge:
        raise ParameterError(name, value, f"must be >= {ge:g}")
    if le is not None and not v <= le:
        raise ParameterError(name, value, f"must be <= {le:g}")
    return v


def as_float_array(name: str, value: object) -> np.ndarray:
    """``value`` (a number or an array of any shape) as a float array; booleans and strings
    are refused by name (numpy would read True as 1.0 and "10" as 10.0). Finiteness is the
    caller's check."""
    raw = np.asarray(value)
    bad = raw.dtype.kind in "bUS"
    if not bad and (raw.dtype.kind == "O" or isinstance(value, (list, tuple))):
        # a list mixing True with floats becomes a float array: look at the elements
        bad = any(isinstance(e, NOT_NUMBERS) for e in np.asarray(value, dtype=object).ravel())
    if bad:
        raise ParameterError(name, value if raw.size < 5 else f"array of {raw.dtype}",
                             "must be numbers, not booleans or strings")
    try:
        return raw.astype(float)
    except (TypeError, ValueError):
        raise ParameterError(name, value if raw.size < 5 else "array", "must be numbers") from None
