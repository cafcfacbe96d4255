"""FMI plumbing shared by the beam, uvlm and flightdyn FMUs (pythonfmu 0.7.0, FMI 2.0 CS)."""
from .build import build_fmu, source_digests
from .slave import SharpSlave
from .variables import Enumeration

__all__ = ["Enumeration", "SharpSlave", "build_fmu", "source_digests"]
