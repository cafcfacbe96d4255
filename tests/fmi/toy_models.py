"""Toy libraries and slaves used only by the FMI tests: a damped spring-mass chain of n
degrees of freedom (array-valued state, model data read from resources/) and a first-order lag."""
import json
import threading

import numpy as np
from pythonfmu.enums import Fmi2Status

from sharpfmu.common.fmi import Enumeration, SharpSlave
from sharpfmu.common.validation import finite_number, index

G = 9.81
CHAIN = {"masses": [1.0, 2.0, 1.5], "stiffness": [100.0, 80.0, 60.0]}  # model data of the test chain


class Chain:
    """Spring-mass chain fixed to a wall: M a + c v + K x = F (+ gravity), Newmark average acceleration.

    masses (n,) kg, stiffness (n,) N/m (spring i joins mass i to mass i-1, spring 0 to the wall),
    damping c N.s/m on every mass. State x, v, a (n,) in m, m/s, m/s2.
    """

    def __init__(self, masses, stiffness, damping, stiffness_scale=1.0, gravity=False):
        n = len(masses)
        k = stiffness_scale * np.asarray(stiffness, float)
        self.M = np.diag(masses)
        self.C = damping * np.eye(n)
        self.K = np.diag(k + np.append(k[1:], 0.0)) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
        self.g = -G * np.asarray(masses, float) if gravity else np.zeros(n)
        self.x, self.v, self.a = np.zeros(n), np.zeros(n), np.zeros(n)
        self.n_steps = 0

    def step(self, dt, F):
        """One Newmark step (gamma = 1/2, beta = 1/4) under constant loads F (n,) N."""
        x_pred = self.x + dt * self.v + dt**2 / 4 * self.a
        v_pred = self.v + dt / 2 * self.a
        lhs = self.M + dt / 2 * self.C + dt**2 / 4 * self.K
        self.a = np.linalg.solve(lhs, F + self.g - self.C @ v_pred - self.K @ x_pred)
        self.x = x_pred + dt**2 / 4 * self.a
        self.v = v_pred + dt / 2 * self.a
        self.n_steps += 1

    def energy(self):
        """Kinetic plus elastic energy, J."""
        return 0.5 * self.v @ self.M @ self.v + 0.5 * self.x @ self.K @ self.x


class ChainSlave(SharpSlave):
    """FMU of the chain: loads in, displacements, velocities and energy out."""

    description = "Damped spring-mass chain (sharpfmu FMI test model)"

    def declare(self):
        data = json.loads(self.resource("chain.json").read_text())
        self.data = data
        n = len(data["masses"])
        self.parameter("stiffness_scale", 1.0, unit="1", description="factor on every spring stiffness")
        self.parameter("damping", 0.5, unit="N.s/m", description="viscous damping on every mass")
        self.parameter("gravity", True, type=bool, description="apply gravity (-z) to the masses")
        self.input("F", shape=(n,), unit="N", description="external force on each mass")
        self.output("x", shape=(n,), unit="m", description="displacement of each mass")
        self.output("v", shape=(n,), unit="m/s", description="velocity of each mass")
        self.output("energy", unit="J", description="kinetic plus elastic energy")
        self.output("n_steps", type=int, description="number of steps taken")

    def initialize(self):
        io = self.io
        chain = Chain(self.data["masses"], self.data["stiffness"], float(io.damping),
                      float(io.stiffness_scale), bool(io.gravity))
        self._write(chain)
        return chain

    def step(self, t, dt):
        self.library.step(dt, self.io.F)
        self._write(self.library)

    def _write(self, chain):
        self.io.x[:] = chain.x
        self.io.v[:] = chain.v
        self.io.energy[...] = chain.energy()
        self.io.n_steps[...] = chain.n_steps


LAG_METHODS = ("exact", "euler")


class Lag:
    """First-order lag tau y' = u - y for inputs held over a step: discretised exactly, or by
    explicit Euler (``method`` "euler")."""

    def __init__(self, tau, y0=0.0, method="exact"):
        self.tau, self.y, self.method = tau, y0, method

    def step(self, dt, u):
        gain = dt / self.tau if self.method == "euler" else 1.0 - np.exp(-dt / self.tau)
        self.y += (u - self.y) * gain


class SavingLag(Lag):
    """The lag saving only what evolves (y; tau and the method are constant data), as the sharpfmu
    libraries do (SharpSlave's FMU states then hold ``save()``, not a copy of the library)."""

    def save(self):
        return self.y

    def restore(self, saved):
        self.y = saved


class LagSlave(SharpSlave):
    """FMU of the lag: u in, y out."""

    description = "First-order lag (sharpfmu FMI test model)"
    step_size = 0.05
    stop_time = 2.0

    def declare(self):
        self.parameter("tau", 0.3, unit="s", description="time constant")
        self.parameter("method", 0, type=int, description="discretisation of a step",
                       enumeration=Enumeration("LagMethod", "discretisation of the lag", LAG_METHODS,
                                               ("exact for held inputs", "explicit Euler")))
        self.input("u", unit="1", start=1.0, description="input signal")
        self.output("y", unit="1", description="lagged signal")

    def initialize(self):
        return Lag(finite_number("tau", float(self.io.tau), positive=True),
                   method=LAG_METHODS[index("method", int(self.io.method), len(LAG_METHODS))])

    def step(self, t, dt):
        self.library.step(dt, float(self.io.u))
        self.io.y[...] = self.library.y


class FaultySlave(LagSlave):
    """The lag with a library that cannot be copied (it holds a lock): its fmi2GetFMUstate is a
    fault of the FMU (an exception escaping to pythonfmu: fmi2Fatal), for the fatal-state tests."""

    description = "First-order lag whose state cannot be saved (sharpfmu FMI test model)"

    def initialize(self):
        lag = super().initialize()
        lag.lock = threading.Lock()
        return lag


class GreetingSlave(LagSlave):
    """The lag, logging a message from its constructor (as a foreign FMU may): the message is
    still queued at an fmi2FreeInstance that follows fmi2Instantiate."""

    description = "First-order lag that greets from its constructor (sharpfmu FMI test model)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.log("hello from __init__", Fmi2Status.warning)
