"""The template component: a thin port wrapper around :class:`structural.template_model.TemplateModel`.

Physics (thesis sections 3.5, 4.2 and Appendix C: a 3D frame of Timoshenko/Rayleigh-Love
beams joining rigid conductors, three jacks pinned at the mud-mat), the data file, the
modal scheme and its energy bookkeeping are documented in :mod:`structural.frame`,
:mod:`structural.template_model`, :mod:`structural.modal` and ``docs/template.md``.

Ports (one coupled sleeve, default the file's ``default_sleeve``, SP2 for the shipped
Britannia layout; global x, y horizontal, z down; arrays are x, y, z components):

* inputs ``F_sleeve`` (N) and ``M_sleeve`` (N m): load on the sleeve about its reference
  point (the node centre, at the sleeve's mid-height), at t_n;
* state outputs (no feedthrough) ``u_sleeve``, ``rot_sleeve``, ``v_sleeve``,
  ``omega_sleeve``; a point at depth d below the reference point moves by
  ``dx = rot_y d``, ``dy = -rot_x d`` beyond the translation;
* ``a_sleeve``, ``alpha_sleeve`` and ``a_accel`` (the file's accelerometers) at t_n depend
  directly on the inputs at t_n (they are the accelerations the next step applies);
* energies: ``E_kin``, ``E_strain``, ``W_sleeve``, ``W_gravity``, ``W_damp``; with
  ``E_strain_0`` the start value, ``E_kin + E_strain - E_strain_0 = W_sleeve + W_gravity -
  W_damp`` to round-off.

Initialisation: static equilibrium under self-weight and the initial ``F_sleeve``,
``M_sleeve`` (``static_init``), at rest; nothing moves until the loads change.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from cosim.component import Component, component, reads_any
from cosim.errors import ParameterError
from cosim.ports import input_port, non_negative, output_port, parameter, positive

__all__ = ["Template"]

_ACC = ("F_sleeve", "M_sleeve")
_ENERGIES = frozenset({"E_kin", "E_strain", "W_sleeve", "W_gravity", "W_damp"})
_ACCELERATIONS = frozenset({"a_sleeve", "alpha_sleeve", "a_accel"})


def _spec(path: str) -> Any:
    """The validated file (cached per path and modification time: port shapes ask often)."""
    import os

    try:
        stamp = os.stat(path).st_mtime_ns if path else 0
    except OSError:
        stamp = -1
    return _load(path, stamp)


@functools.lru_cache(maxsize=8)
def _load(path: str, stamp: int) -> Any:
    from structural.template_model import load_template

    return load_template(path or None)


def _n_accel(self: Any) -> int:
    try:
        return max(len(_spec(self.template_file).accelerometers), 1)
    except Exception:  # a bad file: setup reports it properly
        return 1


def _integer_at_least_one(instance: Any, attribute: Any, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        owner = getattr(instance, "instance_name", None) or type(instance).__name__
        raise ParameterError(f"{owner}: parameter {attribute.name!r} = {value!r} is invalid; expected an integer >= 1")


def _reduction_ok(instance: Any, attribute: Any, value: Any) -> None:
    if value not in ("craig_bampton", "none"):
        owner = getattr(instance, "instance_name", None) or type(instance).__name__
        raise ParameterError(f"{owner}: parameter 'reduction' = {value!r} is invalid; expected 'craig_bampton' or 'none'")


@component
class Template(Component):
    """Subsea template: 3D frame of Timoshenko beams with rigid conductors, one coupled sleeve."""

    description = "Subsea template (3D Timoshenko frame, rigid conductors, pinned jacks; modal scheme)"

    template_file: str = parameter("", description="template TOML file ('' = the shipped Britannia layout)")
    sleeve: str = parameter("", description="coupled sleeve node ('' = the file's default_sleeve)")
    refinement: int = parameter(1, description="elements per member = file's elements x refinement", validator=_integer_at_least_one)
    reduction: str = parameter("craig_bampton", description="'craig_bampton' (sleeve DOFs as boundary) or 'none' (all modes)", validator=_reduction_ok)
    cutoff: float = parameter(2000.0, unit="Hz", description="Craig-Bampton cut-off of the fixed-interface modes", validator=positive)
    damping_f1: float = parameter(1.0, unit="Hz", description="Rayleigh damping: first frequency", validator=positive)
    damping_f2: float = parameter(100.0, unit="Hz", description="Rayleigh damping: second frequency", validator=positive)
    damping_zeta1: float = parameter(0.0, unit="1", description="damping ratio at damping_f1 (both 0: undamped)", validator=non_negative)
    damping_zeta2: float = parameter(0.0, unit="1", description="damping ratio at damping_f2 (both 0: undamped)", validator=non_negative)
    g: float = parameter(9.81, unit="m/s2", description="gravitational acceleration (along +z, down)", validator=non_negative)
    warping: bool = parameter(False, description="flange-bending (warping) torsion of plate girders on")
    static_init: bool = parameter(True, description="start in static equilibrium under self-weight and the initial sleeve load")

    F_sleeve: np.ndarray = input_port(0.0, unit="N", description="force on the sleeve at its reference point (x, y, z)", shape=(3,))
    M_sleeve: np.ndarray = input_port(0.0, unit="N.m", description="moment on the sleeve about its reference point (x, y, z)", shape=(3,))

    u_sleeve: np.ndarray = output_port(0.0, unit="m", description="sleeve reference point displacement (x, y, z)", shape=(3,))
    rot_sleeve: np.ndarray = output_port(0.0, unit="rad", description="sleeve rotation about x, y, z", shape=(3,))
    v_sleeve: np.ndarray = output_port(0.0, unit="m/s", description="sleeve reference point velocity (x, y, z)", shape=(3,))
    omega_sleeve: np.ndarray = output_port(0.0, unit="rad/s", description="sleeve angular velocity about x, y, z", shape=(3,))
    a_sleeve: np.ndarray = output_port(0.0, unit="m/s2", description="sleeve reference point acceleration (x, y, z)", shape=(3,), depends_on=_ACC)
    alpha_sleeve: np.ndarray = output_port(0.0, unit="rad/s2", description="sleeve angular acceleration about x, y, z", shape=(3,), depends_on=_ACC)
    a_accel: np.ndarray = output_port(0.0, unit="m/s2", description="readings of the file's accelerometers, in file order", shape=lambda self: (_n_accel(self),), depends_on=_ACC)
    E_kin: float = output_port(0.0, unit="J", description="kinetic energy (at t_n - h/2)")
    E_strain: float = output_port(0.0, unit="J", description="strain energy incl. the static deflection's")
    W_sleeve: float = output_port(0.0, unit="J", description="work done on the template by F_sleeve and M_sleeve")
    W_gravity: float = output_port(0.0, unit="J", description="work done by the (buoyant) self-weight")
    W_damp: float = output_port(0.0, unit="J", description="work dissipated by Rayleigh damping")

    # ---------------------------------------------------------------- contract
    def setup(self, start_time: float = 0.0) -> None:
        super().setup(start_time)
        from structural.checks import SpecError
        from structural.template_model import TemplateModel

        label = self._label()
        try:
            spec = _spec(self.template_file)
        except SpecError as exc:
            raise ParameterError(f"{label}: parameter 'template_file' = {self.template_file!r}: {exc}") from exc
        sleeve = self.sleeve or spec.default_sleeve
        if sleeve not in spec.nodes:
            raise ParameterError(f"{label}: parameter 'sleeve' = {self.sleeve!r} is not a node of {spec.source}; "
                                 f"expected one of {', '.join(spec.nodes)}")
        damping = None
        if self.damping_zeta1 > 0 or self.damping_zeta2 > 0:
            if self.damping_f1 == self.damping_f2:
                raise ParameterError(f"{label}: parameters 'damping_f1' and 'damping_f2' are both {self.damping_f1!r} Hz; "
                                     "Rayleigh damping needs two different frequencies")
            damping = (self.damping_f1, self.damping_f2, self.damping_zeta1, self.damping_zeta2)
        try:
            self.model = TemplateModel(spec, sleeves=(sleeve,), refinement=int(self.refinement), reduction=self.reduction,
                                       cutoff_hz=self.cutoff, damping=damping, g=self.g, warping=bool(self.warping))
        except SpecError as exc:
            raise ParameterError(f"{label}: {exc}") from exc
        # The loads are one vector the setters write into (F_sleeve, M_sleeve are views of
        # it); the motion and acceleration outputs are views of the model's arrays, which
        # its step and accelerations_into write in place: no copies, no gathering per step.
        loads = self._loads = np.zeros(6)
        self.F_sleeve, self.M_sleeve = loads[:3], loads[3:]
        m = self.model
        u, v = m.motion
        self.u_sleeve, self.rot_sleeve, self.v_sleeve, self.omega_sleeve = u[:3], u[3:], v[:3], v[3:]
        self.a_sleeve, self.alpha_sleeve = m.acc[:3], m.acc[3:6]
        if spec.accelerometers:
            self.a_accel = m.acc[6:]
        self._energies = self.model.energies = True
        self._accelerations = True
        self._publish()

    def select_outputs(self, names: frozenset[str] | None) -> None:
        """Keep the energy and work bookkeeping only when one of those outputs is read, and
        evaluate the accelerations only when one of theirs is; the others read NaN for the
        whole run.  Every other output and the state are the same to the bit either way
        (neither feeds back into the motion)."""
        self._energies = reads_any(names, _ENERGIES)
        self._accelerations = reads_any(names, _ACCELERATIONS)
        self.model.energies = self._energies
        if not self._accelerations:
            self.model.acc[...] = math.nan
            self.a_accel[...] = math.nan
        self._publish()

    def initialise(self) -> None:
        if self.static_init:
            self.model.initialise(self._loads)
        else:
            self.model.start()
        self.E_strain_0 = self.model.E_strain
        self._publish()
        self.evaluate()

    def static_solve(self) -> None:
        """Static deflection under self-weight and the current F_sleeve, M_sleeve, at rest."""
        self.model.initialise(self._loads)
        self.E_strain_0 = self.model.E_strain
        self._publish()
        self.evaluate()

    def max_step(self) -> float:
        return self.model.max_step()

    def evaluate(self) -> None:
        if self._accelerations:
            self.model.accelerations_into(self._loads)

    def do_step(self, t: float, h: float) -> None:
        self.model.step(h, self._loads)
        if self._energies:
            self._publish()

    def _publish(self) -> None:
        """The energy outputs (the motion outputs are views the model keeps current)."""
        if not self._energies:
            self.E_kin = self.E_strain = self.W_sleeve = self.W_gravity = self.W_damp = math.nan
            return
        m = self.model
        self.E_kin = m.E_kin
        self.E_strain = m.E_strain
        self.W_sleeve = m.W_sleeve
        self.W_gravity = m.W_gravity
        self.W_damp = m.W_damp

    def get_state(self) -> Any:
        return self.model.state()

    def set_state(self, state: Any) -> None:
        self.model.set_state(state)
        self._publish()

    # ---------------------------------------------------------------- information
    def natural_frequencies(self, n: int | None = None) -> np.ndarray:
        """Natural frequencies (Hz) of the integrated model (after ``setup``)."""
        return self.model.natural_frequencies(n)
