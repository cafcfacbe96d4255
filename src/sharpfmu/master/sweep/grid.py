"""The points of a sweep: the cartesian product of named axes, or an explicit list."""
import itertools
import numbers

RESERVED = ("point", "status", "error")  # columns every sweep table has


def _check_value(name, value):
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, str)):
        raise ValueError(f"axis {name!r}: values must be numbers or strings, got {value!r}")


class Grid:
    """``Grid(sigma=[0.1, 0.2], V=[20, 25])``: every combination (the last axis varies fastest);
    ``Grid.from_points([{"sigma": 0.1, "V": 20}, ...])``: exactly those points.
    ``names``: the axis names in order; ``points``: tuple of {name: value}."""

    def __init__(self, **axes):
        for name, values in axes.items():
            values = list(values)
            if not values:
                raise ValueError(f"empty grid: axis {name!r} has no values")
            for v in values:
                _check_value(name, v)
            axes[name] = values
        self._set(tuple(axes), [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())])

    @classmethod
    def from_points(cls, points, names=None):
        """A grid of the given points (dicts); ``names``: the axes (default: the first point's keys)."""
        points = [dict(p) for p in points]
        names = tuple(names if names is not None else points[0] if points else ())
        for k, p in enumerate(points):
            if set(p) != set(names):
                unknown, missing = sorted(set(p) - set(names)), sorted(set(names) - set(p))
                raise ValueError(f"point {k}: unknown axis names {unknown}, missing {missing} "
                                 f"(axes: {list(names)})")
            for name in names:
                _check_value(name, p[name])
        grid = cls.__new__(cls)
        grid._set(names, [{name: p[name] for name in names} for p in points])
        return grid

    def _set(self, names, points):
        if not names or not points:
            raise ValueError("empty grid: no axes or no points")
        clash = [n for n in names if n in RESERVED or not isinstance(n, str) or not n.isidentifier()]
        if clash:
            raise ValueError(f"axis names {clash} are not identifiers or are reserved ({', '.join(RESERVED)})")
        self.names, self.points = names, tuple(points)

    def __len__(self):
        return len(self.points)

    def __repr__(self):
        return f"Grid({len(self)} points over {', '.join(self.names)})"
