"""FMI plumbing shared by the beam, uvlm and flightdyn FMUs (pythonfmu 0.7.0, FMI 2.0 CS).

``build_fmu`` and ``source_digests`` (.build: pythonfmu's builder, fmpy) are imported on first use,
so that an FMU's slave loads neither.
"""
from .slave import SharpSlave
from .variables import Enumeration

__all__ = ["Enumeration", "SharpSlave", "build_fmu", "source_digests"]


def __getattr__(name):
    if name in ("build_fmu", "source_digests"):
        from . import build
        return getattr(build, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
