"""Test-only rigid bodies standing in for the pile and the template sleeve in contact tests.

Both integrate with the central-difference (leapfrog) scheme of the pile, forces at t_n:
``v_{n+1/2} = v_{n-1/2} + h F_n / m``, ``x_{n+1} = x_n + h v_{n+1/2}`` (started with a half
kick from the initial velocity), and accumulate the work of their forces as
``sum F_n . (x_{n+1} - x_n)`` and the impulse ``sum F_n h``.
"""

from __future__ import annotations

import numpy as np

from components.oscillator import Leapfrog
from cosim.component import Component, component
from cosim.ports import input_port, output_port, parameter, positive


@component
class RigidSleeve(Component):
    """A free rigid sleeve: mass and rotary inertia about its reference point (test part)."""

    description = "Rigid sleeve (test part)"

    m: float = parameter(1000.0, unit="kg", description="mass", validator=positive)
    J: float = parameter(500.0, unit="kg.m2", description="rotary inertia about each axis through the reference point", validator=positive)
    v0: np.ndarray = parameter(np.zeros(3), unit="m/s", description="initial velocity", shape=(3,))
    F_sleeve: np.ndarray = input_port(0.0, unit="N", description="force", shape=(3,))
    M_sleeve: np.ndarray = input_port(0.0, unit="N.m", description="moment about the reference point", shape=(3,))
    u_sleeve: np.ndarray = output_port(0.0, unit="m", description="displacement", shape=(3,))
    rot_sleeve: np.ndarray = output_port(0.0, unit="rad", description="rotation", shape=(3,))
    v_sleeve: np.ndarray = output_port(0.0, unit="m/s", description="velocity", shape=(3,))
    omega_sleeve: np.ndarray = output_port(0.0, unit="rad/s", description="angular velocity", shape=(3,))
    impulse: np.ndarray = output_port(0.0, unit="N.s", description="impulse of F_sleeve", shape=(3,))
    angular_impulse: np.ndarray = output_port(0.0, unit="N.m.s", description="impulse of M_sleeve", shape=(3,))
    E_kin: float = output_port(0.0, unit="J", description="kinetic energy at t_n - h/2 (leapfrog half-step velocities)")

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self._t = Leapfrog(np.zeros(3), np.array(self.v0, float))
        self._r = Leapfrog(np.zeros(3), np.zeros(3))
        self.v_sleeve = np.array(self.v0, float)
        self.E_kin = 0.5 * self.m * float(self.v_sleeve @ self.v_sleeve)

    def do_step(self, t: float, h: float) -> None:
        self._t.step(np.array(self.F_sleeve), self.m, h)
        self._r.step(np.array(self.M_sleeve), self.J, h)
        self.impulse = self.impulse + h * self.F_sleeve
        self.angular_impulse = self.angular_impulse + h * self.M_sleeve
        self.u_sleeve, self.v_sleeve = self._t.x.copy(), self._t.velocity.copy()
        self.rot_sleeve, self.omega_sleeve = self._r.x.copy(), self._r.velocity.copy()
        self.E_kin = 0.5 * self.m * float(self._t.v_half @ self._t.v_half) + 0.5 * self.J * float(self._r.v_half @ self._r.v_half)


@component
class RigidPile(Component):
    """A rigid pile translating laterally; its n sleeve nodes move together (test part)."""

    description = "Rigid translating pile (test part)"

    n: int = parameter(4, description="number of sleeve nodes")
    m: float = parameter(1000.0, unit="kg", description="mass", validator=positive)
    v0_x: float = parameter(0.0, unit="m/s", description="initial velocity along x")
    q_sleeve_x: np.ndarray = input_port(0.0, unit="N", description="forces on the nodes along x", shape=lambda s: (s.n,))
    q_sleeve_y: np.ndarray = input_port(0.0, unit="N", description="forces on the nodes along y", shape=lambda s: (s.n,))
    u_sleeve_x: np.ndarray = output_port(0.0, unit="m", description="x displacement of the nodes", shape=lambda s: (s.n,))
    u_sleeve_y: np.ndarray = output_port(0.0, unit="m", description="y displacement of the nodes", shape=lambda s: (s.n,))
    du_sleeve_x: np.ndarray = output_port(0.0, unit="m/s", description="x velocity of the nodes", shape=lambda s: (s.n,))
    du_sleeve_y: np.ndarray = output_port(0.0, unit="m/s", description="y velocity of the nodes", shape=lambda s: (s.n,))

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self._lf = Leapfrog(np.zeros(2), np.array([self.v0_x, 0.0]))
        self._publish()

    def _publish(self) -> None:
        x, v = self._lf.x, self._lf.velocity
        self.u_sleeve_x[...], self.u_sleeve_y[...] = x[0], x[1]
        self.du_sleeve_x[...], self.du_sleeve_y[...] = v[0], v[1]

    def do_step(self, t: float, h: float) -> None:
        self._lf.step(np.array([self.q_sleeve_x.sum(), self.q_sleeve_y.sum()]), self.m, h)
        self._publish()
