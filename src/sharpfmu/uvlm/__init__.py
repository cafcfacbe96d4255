"""Unsteady vortex-lattice method (Murua et al., Sec. II and IV.A-B); no FMI imports.

Public API: ``UVLM``, ``UVLMState`` (solver), ``UVLMParams``, ``UVLMInputs``,
``UVLMOutputs``, ``UVLMDocument``, ``Surface``, ``Gust``, ``Turbulence`` (params), ``rectangular_surface``,
``span_stations`` (lattice); ``sharpfmu.uvlm.io`` reads and writes a UVLMDocument.

The names are imported on first use (PEP 562), so that reading a case's aerodynamic data
(sharpfmu.uvlm.params) does not load numba and the kernels.
"""
from importlib import import_module

# public name -> the module that defines it
_HOME = {"UVLM": "solver", "UVLMState": "solver", "rectangular_surface": "lattice", "span_stations": "lattice",
         **{name: "params" for name in ("Gust", "Surface", "Turbulence", "UVLMDocument", "UVLMInputs",
                                        "UVLMOutputs", "UVLMParams")}}

__all__ = list(_HOME)


def __getattr__(name):
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_HOME[name]}"), name)
