"""Flight dynamics around the structure (SHARP Eqs. 28-29, Sec. V.D); no FMI imports.

Public API: ``FlightParams``, ``Channel``, ``Schedule``, ``FlightInputs``, ``FlightOutputs``,
``commands`` (params), ``FlightDynamics``, ``FlightState`` (vehicle: ``step(t, dt, inputs)``,
``save``/``restore``), ``io`` (the parameter document: ``write``, ``read``), ``isa``,
``Atmosphere`` (atmosphere), ``Commands``, ``KINDS`` (schedules), ``Propulsion``,
``RigidBody``, ``RigidBodyParams``, ``RigidState`` (rigid_body), ``inertial``, ``euler_321``,
``euler_321_to_quat`` (kinematics). The FMU wraps it in ``src/sharpfmu/flightdyn/fmu.py``.
"""
from sharpfmu.flightdyn.atmosphere import Atmosphere, isa
from sharpfmu.flightdyn.kinematics import euler_321, euler_321_to_quat, inertial
from sharpfmu.flightdyn.params import Channel, FlightInputs, FlightOutputs, FlightParams, Schedule, commands
from sharpfmu.flightdyn.propulsion import Propulsion
from sharpfmu.flightdyn.rigid_body import RigidBody, RigidBodyParams, RigidState
from sharpfmu.flightdyn.schedules import KINDS, Commands
from sharpfmu.flightdyn.vehicle import FlightDynamics, FlightState

__all__ = ["Atmosphere", "isa", "euler_321", "euler_321_to_quat", "inertial", "Channel", "FlightInputs",
           "FlightOutputs", "FlightParams", "Schedule", "commands", "Propulsion", "RigidBody", "RigidBodyParams",
           "RigidState", "KINDS", "Commands", "FlightDynamics", "FlightState"]
