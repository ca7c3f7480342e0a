"""Hammer and pile + soil as ONE component: the monolithic reference of the single blow.

The same building blocks as the co-simulation (:class:`~components.hammer.Hammer` and
:class:`~components.pile.Pile`, i.e. :class:`~structural.hammer_model.HammerModel` and
:class:`~structural.pile_model.PileModel` behind them), coupled inside one component in
the order the Jacobi master uses: the pile's state outputs at t_n (``w_head``,
``v_head``) drive the hammer, whose forces at t_n (``F_head`` depends directly on
``w_head``, eq. 3.18) drive the pile; then both advance to t_{n+1}.  No equation is
written again here: a run of this component reproduces the co-simulated
``scenarios/single_blow.py`` to round-off, and the difference in wall time between the
two is the cost of the co-simulation master (``benchmarks/single_blow.py``).

Ports are the parts' ports named ``hammer.<port>`` and ``pile.<port>``; the internally
coupled ones (hammer inputs, pile head inputs) are locals.  The sleeve inputs
``pile.q_sleeve_x/_y`` stay inputs, for the contact component.
"""

from __future__ import annotations

from cosim.assembly import Assembly

from .hammer import Hammer
from .pile import Pile, hammer_lateral_parameters

__all__ = ["HammerPile", "HAMMER_TO_PILE", "PILE_TO_HAMMER"]

#: the wiring of the single-blow scenario (output of one part -> input of the other)
HAMMER_TO_PILE = (("F_head", "F_head"), ("Q_head_x", "Q_head_x"), ("Q_head_y", "Q_head_y"))
PILE_TO_HAMMER = (("w_head", "w_head"), ("v_head", "v_head"))


class HammerPile(Assembly):
    """Hammer on a pile in soil, stepped as one component."""

    description = "Hammer + pile + soil in one component (reference for the single-blow co-simulation)"

    def __init__(self, hammer: Hammer | None = None, pile: Pile | None = None):
        hammer = hammer if hammer is not None else Hammer()
        pile = pile if pile is not None else Pile(**hammer_lateral_parameters(hammer.lateral_properties()))
        internal = [f"hammer.{i}" for _, i in PILE_TO_HAMMER] + [f"pile.{i}" for _, i in HAMMER_TO_PILE]
        # the pile first, as in the scenario: it settles under the hammer's static load
        super().__init__({"pile": pile, "hammer": hammer}, internal=internal)
        self.hammer, self.pile = hammer, pile

    def couple(self) -> None:
        hammer, pile = self.hammer, self.pile
        for out, inp in PILE_TO_HAMMER:
            setattr(hammer, inp, getattr(pile, out))
        hammer.evaluate()
        for out, inp in HAMMER_TO_PILE:
            setattr(pile, inp, getattr(hammer, out))
