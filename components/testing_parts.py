"""Small components used to verify others (not physical models of anything in the thesis).

:class:`DashpotPile`: a semi-infinite pile seen from its head, ``F = Z v`` with
``Z = E A / c`` (the impedance of a semi-infinite rod), optionally in parallel with a spring ``k`` to
ground so that it can carry a static load.  Input ``F_head`` (N, compression positive,
z down); outputs ``w_head`` (a state) and ``v_head = (F_head - k w_head) / Z`` (direct
feedthrough).  The head moves by explicit Euler, ``w_{n+1} = w_n + h v_n``, which is
stable for ``h < 2 Z / k_coupling`` where ``k_coupling`` is the stiffness of whatever
drives it (the hammer's anvil spring): choose ``h`` well below ``Z / k_coupling``.
"""

from __future__ import annotations

import math

from cosim.component import Component, component
from cosim.ports import finite, input_port, non_negative, output_port, parameter, positive

__all__ = ["DashpotPile", "pile_impedance"]


def pile_impedance(area: float, E: float = 2.1e11, rho: float = 7800.0) -> float:
    """Axial impedance EA/c = A sqrt(E rho) of a rod (N.s/m)."""
    return area * math.sqrt(E * rho)


@component
class DashpotPile(Component):
    """Semi-infinite pile head: dashpot Z (and optional spring k) to ground."""

    description = "Semi-infinite pile as a dashpot Z = EA/c (test part)"

    Z: float = parameter(2.87e6, unit="N.s/m", description="pile impedance EA/c", validator=positive)
    k: float = parameter(0.0, unit="N/m", description="optional spring to ground (static support)", validator=non_negative)
    w0: float = parameter(0.0, unit="m", description="head position when unloaded", validator=finite)
    settle: bool = parameter(True, description="initialise() puts the head in static equilibrium under F_head (k > 0)")
    F_head: float = input_port(0.0, unit="N", description="force on the pile head (compression +)")
    w_head: float = output_port(0.0, unit="m", description="head displacement (z down)")
    v_head: float = output_port(0.0, unit="m/s", description="head velocity", depends_on=("F_head",))

    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        self.w_head = self.w0

    def initialise(self) -> None:
        if self.settle and self.k > 0.0:
            self.w_head = self.w0 + self.F_head / self.k
        self.evaluate()

    def evaluate(self) -> None:
        self.v_head = (self.F_head - self.k * (self.w_head - self.w0)) / self.Z

    def do_step(self, t: float, h: float) -> None:
        self.w_head = self.w_head + h * self.v_head
