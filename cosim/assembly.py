"""Several components stepped as one: the building block of monolithic reference models.

An :class:`Assembly` owns named parts (ordinary components) and presents their ports as
its own, named ``"part.port"``.  Ports that the assembly couples internally are demoted to
locals (recordable, not connectable).  A subclass implements :meth:`Assembly.couple`, the
transfer of values between parts at a communication point, and may override
:meth:`Assembly.do_step`; by default every part steps with the inputs of t_n, as under
the Jacobi master, and the parts are coupled again at t_{n+1}.  Because an assembly ends
every call with :meth:`couple`, its outputs are complete at each communication point and
are states as seen from outside, except those a part declares as depending directly on
one of the assembly's own (non-internal) inputs: these keep that ``depends_on`` (as
``"part.input"``), and :meth:`Assembly.evaluate` then evaluates the parts and couples them
again under the new inputs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import attrs

from .component import Component
from .ports import Causality, Port

__all__ = ["Assembly"]


class Assembly(Component):
    """Parts stepped together; see the module docstring."""

    def __init__(self, parts: Mapping[str, Component], internal: Iterable[str] = ()):
        self.parts = dict(parts)
        self.internal = set(internal)
        for ref in self.internal:
            part, _, port = ref.partition(".")
            if part not in self.parts or port not in self.parts[part].ports:
                raise KeyError(f"{type(self).__name__}: internal port {ref!r} does not exist")

    # ------------------------------------------------------------------ ports
    @property
    def ports(self) -> dict[str, Port]:
        out: dict[str, Port] = {}
        for pname, part in self.parts.items():
            for name, port in part.ports.items():
                full = f"{pname}.{name}"
                changes: dict[str, Any] = {"name": full}
                if full in self.internal:
                    changes.update(causality=Causality.LOCAL, depends_on=None)
                elif port.causality is Causality.OUTPUT:
                    changes["depends_on"] = self._external_deps(pname, part, port)
                out[full] = attrs.evolve(port, **changes)
        return out

    def _external_deps(self, pname: str, part: Component, port: Port) -> tuple[str, ...]:
        """The assembly inputs (``"part.input"``) an output of a part depends on directly."""
        part_ports = part.ports
        deps = port.depends_on
        if deps is None:
            deps = tuple(n for n, p in part_ports.items() if p.causality is Causality.INPUT)
        return tuple(
            f"{pname}.{d}" for d in deps
            if f"{pname}.{d}" not in self.internal
            and d in part_ports and part_ports[d].causality is Causality.INPUT
        )

    def _has_external_feedthrough(self) -> bool:
        flag = getattr(self, "_feedthrough", None)
        if flag is None:
            flag = any(
                self._external_deps(pname, part, port)
                for pname, part in self.parts.items()
                for port in part.ports.values()
                if port.causality is Causality.OUTPUT
            )
            self._feedthrough = flag
        return flag

    @property
    def parameters(self) -> dict[str, Any]:
        return {f"{p}.{k}": v for p, part in self.parts.items() for k, v in part.parameters.items()}

    def _route(self, names: Sequence[str]) -> list[tuple[str, str]]:
        routed = []
        for full in names:
            part, _, name = full.partition(".")
            if part not in self.parts:
                raise KeyError(f"{self._label()}: no part {part!r} (parts: {', '.join(self.parts)})")
            routed.append((part, name))
        return routed

    def make_getter(self, names: Sequence[str]) -> Callable[[], list[Any]]:
        # one batched getter per part; names keep their order in the returned list
        routed = self._route(names)
        by_part: dict[str, list[int]] = {}
        for i, (p, _) in enumerate(routed):
            by_part.setdefault(p, []).append(i)
        batches = [(self.parts[p].make_getter([routed[i][1] for i in idx]), idx) for p, idx in by_part.items()]
        if len(batches) == 1:
            return batches[0][0]
        n = len(names)

        def get_all() -> list[Any]:
            out: list[Any] = [None] * n
            for get, idx in batches:
                for i, v in zip(idx, get()):
                    out[i] = v
            return out

        return get_all

    def make_setter(self, names: Sequence[str]) -> Callable[[Sequence[Any]], None]:
        setters = [self.parts[p].make_setter([n]) for p, n in self._route(names)]

        def set_all(values: Sequence[Any]) -> None:
            for s, v in zip(setters, values):
                s([v])

        return set_all

    # ------------------------------------------------------------------ contract
    def couple(self) -> None:
        """Transfer values between the parts at the current communication point."""
        raise NotImplementedError

    def evaluate(self) -> None:
        """Outputs fed through from the assembly's inputs: evaluate the parts, couple again."""
        if not self._has_external_feedthrough():
            return
        for part in self.parts.values():
            part.evaluate()
        self.couple()

    def setup(self, start_time: float = 0.0) -> None:
        self._feedthrough = None  # parameters (and so ports) may have changed since construction
        for name, part in self.parts.items():
            part.instance_name = f"{self._label()}.{name}"
            part.setup(start_time)
        self.couple()

    def initialise(self) -> None:
        for part in self.parts.values():
            part.initialise()
            self.couple()

    def do_step(self, t: float, h: float) -> None:
        for part in self.parts.values():
            part.do_step(t, h)
        self.couple()

    def terminate(self) -> None:
        for part in self.parts.values():
            part.terminate()

    def max_step(self) -> float:
        return min(part.max_step() for part in self.parts.values())

    def get_state(self) -> Any:
        return {name: part.get_state() for name, part in self.parts.items()}

    def set_state(self, state: Any) -> None:
        for name, part in self.parts.items():
            part.set_state(state[name])
