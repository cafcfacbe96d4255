"""Typed, path-aware reading of one TOML table; every error names the full key path."""
import difflib

import numpy as np


class CaseError(ValueError):
    """Invalid case file; the message starts with the offending key path."""


_REQUIRED = object()


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class Table:
    """One TOML table being read.

    Getters mark the key as known; ``done()`` then rejects every key no getter asked
    for. ``path`` is the dotted key path of the table (``""`` for the file itself).
    """

    def __init__(self, data, path=""):
        if not isinstance(data, dict):
            raise CaseError(f"{path or 'case'}: expected a table, got {type(data).__name__}")
        self._data, self.path, self._known = data, path, set()

    def key(self, name):
        """Full dotted path of ``name`` in this table."""
        return f"{self.path}.{name}" if self.path else name

    def error(self, name, message):
        """A CaseError for key ``name`` of this table."""
        return CaseError(f"{self.key(name)}: {message}")

    def names(self):
        """The keys present in this table."""
        return list(self._data)

    def has(self, name):
        self._known.add(name)
        return name in self._data

    def raw(self, name, default=_REQUIRED):
        """The untyped value of ``name`` (``default`` when absent; required without one)."""
        self._known.add(name)
        if name in self._data:
            return self._data[name]
        if default is _REQUIRED:
            raise self.error(name, "missing required key")
        return default

    def real(self, name, default=_REQUIRED, *, positive=False, nonnegative=False, unit=""):
        """A finite float; ``positive``/``nonnegative`` reject impossible values."""
        value = self.raw(name, default)
        if not _is_number(value):
            raise self.error(name, f"expected a number{f' [{unit}]' if unit else ''}, got {value!r}")
        value = float(value)
        if not np.isfinite(value):
            raise self.error(name, f"must be finite, got {value}")
        if positive and value <= 0:
            raise self.error(name, f"must be > 0, got {value}")
        if nonnegative and value < 0:
            raise self.error(name, f"must be >= 0, got {value}")
        return value

    def integer(self, name, default=_REQUIRED, *, minimum=None, choices=None):
        """An integer, optionally bounded below or restricted to ``choices``."""
        value = self.raw(name, default)
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(name, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"must be >= {minimum}, got {value}")
        if choices is not None and value not in choices:
            raise self.error(name, f"must be one of {sorted(choices)}, got {value}")
        return value

    def boolean(self, name, default=_REQUIRED):
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.error(name, f"expected true or false, got {value!r}")
        return value

    def string(self, name, default=_REQUIRED, *, choices=None):
        """A string, optionally one of ``choices``."""
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(name, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def array(self, name, shape, default=_REQUIRED):
        """A finite float array of exactly ``shape`` (nested TOML arrays)."""
        value = self.raw(name, default)
        return self.as_array(name, value, shape)

    def as_array(self, name, value, shape):
        """Check an already-read ``value`` of key ``name`` as a finite array of ``shape``."""
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise self.error(name, f"expected numbers of shape {shape}, got {value!r}") from None
        if arr.shape != tuple(shape) or _has_bool(value):
            raise self.error(name, f"expected numbers of shape {tuple(shape)}, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise self.error(name, "contains NaN or inf")
        return arr

    def table(self, name, default=_REQUIRED):
        """The sub-table ``name`` as a Table (an empty one when absent and ``default`` is {})."""
        value = self.raw(name, default)
        if not isinstance(value, dict):
            raise self.error(name, f"expected a table, got {value!r}")
        return Table(value, self.key(name))

    def tables(self, name):
        """``{child: Table}`` for a table of named tables such as ``[beams.NAME]``."""
        parent = self.table(name, {})
        out = {}
        for child in parent.names():
            out[child] = parent.table(child)
        parent.done()
        return out

    def table_list(self, name):
        """The array of tables ``[[name]]`` as Tables with paths ``name[i]``."""
        value = self.raw(name, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(name, "expected an array of tables ([[...]])")
        return [Table(v, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def allow(self, names):
        """Declare ``names`` as this table's keys now, so an unknown key fails before a missing one."""
        self._known.update(names)
        self.done()

    def done(self):
        """Raise on the first key that no getter asked for, suggesting a close known key."""
        for name in self._data:
            if name not in self._known:
                close = difflib.get_close_matches(name, sorted(self._known), n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                raise CaseError(f"{self.path or 'case file'}: unknown key '{name}'{hint}")


def _has_bool(value):
    if isinstance(value, list):
        return any(_has_bool(v) for v in value)
    return isinstance(value, bool)
