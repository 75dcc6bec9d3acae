"""Typed readers of YAML values: each checks one value and names its key path in the error,
e.g. `controller.gains[2]: expected a number, got str 'x'`."""

from __future__ import annotations

import math
import reprlib
from typing import Any, Callable

import numpy as np

from .errors import InputError


class KeyMap:
    """Reads a mapping key by key and rejects what is left over."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, dict):
            raise InputError(f"{path or 'scenario'}: expected a mapping, got {type(data).__name__}")
        self.data, self.path = data, path
        self.used: set[str] = set()

    def key(self, k: str) -> str:
        return f"{self.path}.{k}" if self.path else k

    def get(self, k: str, conv: Callable[[Any, str], Any], default: Any = ..., ) -> Any:
        self.used.add(k)
        if k not in self.data:
            if default is ...:
                raise InputError(f"{self.key(k)}: required key is missing")
            return default
        return conv(self.data[k], self.key(k))

    def has(self, k: str) -> bool:
        return k in self.data

    def done(self) -> None:
        extra = sorted(set(map(str, self.data)) - self.used)
        if extra:
            name = extra[0] if extra[0].isprintable() and extra[0].strip() == extra[0] != "" else repr(extra[0])
            raise InputError(f"{self.key(name)}: unknown key (allowed: {', '.join(sorted(self.used))})")


SHORT = reprlib.Repr()
SHORT.maxstring, SHORT.maxother, SHORT.maxlist, SHORT.maxdict, SHORT.maxlevel = 40, 40, 4, 4, 2


def shown(v: Any) -> str:
    """`type value`, shortened, for messages: one line even for long strings and big structures."""
    return f"{type(v).__name__} {SHORT.repr(v)}"


def _complex_text(v: str) -> bool:
    try:
        complex(v.replace(" ", ""))
    except ValueError:
        return False
    return "j" in v.lower()


def number(v: Any, path: str) -> float:
    if isinstance(v, complex) or (isinstance(v, str) and _complex_text(v)):
        raise InputError(f"{path}: expected a real number, got the complex value {SHORT.repr(v)} "
                         "(complex numbers are not allowed)")
    if isinstance(v, str) and _float_text(v):
        raise InputError(f"{path}: expected a number, got the string {SHORT.repr(v)} (write it without quotes; "
                         "YAML reads an exponent without a dot, like 1e-3, as text: write 1.0e-3)")
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{path}: expected a number, got {shown(v)}")
    try:
        x = float(v)
    except OverflowError:
        raise InputError(f"{path}: expected a finite number, got an integer beyond the float range "
                         f"({int(v).bit_length()} bits)") from None
    if not math.isfinite(x):
        raise InputError(f"{path}: expected a finite number, got {x}")
    return x


def _float_text(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


def positive(v: Any, path: str) -> float:
    x = number(v, path)
    if x <= 0:
        raise InputError(f"{path}: expected a positive number, got {x}")
    return x


def integer(v: Any, path: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(f"{path}: expected an integer, got {shown(v)}")
    return v


def string(v: Any, path: str) -> str:
    if not isinstance(v, str):
        raise InputError(f"{path}: expected a string, got {shown(v)}")
    return v


def boolean(v: Any, path: str) -> bool:
    if not isinstance(v, bool):
        raise InputError(f"{path}: expected true or false, got {shown(v)}")
    return v


def choice(options: tuple[str, ...]) -> Callable[[Any, str], str]:
    def conv(v: Any, path: str) -> str:
        s = string(v, path)
        if s not in options:
            raise InputError(f"{path}: expected one of {', '.join(options)}, got {SHORT.repr(s)}")
        return s
    return conv


def numbers(v: Any, path: str, levels: int = 2) -> Any:
    """A number or lists of numbers nested at most `levels` deep (2: a matrix); checked entry by entry."""
    if isinstance(v, list):
        if levels == 0:
            raise InputError(f"{path}: expected a number, got a list (nested too deeply: a matrix is a list "
                             "of rows, [[a, b], [c, d]])")
        return [numbers(x, f"{path}[{i}]", levels - 1) for i, x in enumerate(v)]
    return number(v, path)


def floats_text(a: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in a) + "]"


def a_list(v: Any, path: str) -> list:
    if not isinstance(v, list):
        raise InputError(f"{path}: expected a list, got {shown(v)}")
    return v
