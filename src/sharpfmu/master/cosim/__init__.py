"""Co-simulation master on fmpy (Sec. IV.C): units, links, coupling schemes."""
from sharpfmu.master.cosim.unit import StepRejected, Unit
from sharpfmu.master.cosim.links import Link, connections, links_by_name
from sharpfmu.master.cosim.schemes import SCHEMES, GaussSeidel, Jacobi, LinearPredictor, StrongCoupling

__all__ = ["Unit", "StepRejected", "Link", "connections", "links_by_name", "SCHEMES", "Jacobi", "GaussSeidel",
           "StrongCoupling", "LinearPredictor"]
