"""Rayleigh-Love rods (axial motion) assembled from their element energies.

Governing equation (thesis "Structural vibrations induced by pile driving", eq. 3.1 and
3.17 without soil, discretised as eq. B.8)::

    rho A w_tt - rho nu^2 Ip w_zztt - E A w_zz = rho A g

Element e of length d between nodes e and e+1 (:mod:`structural.mesh1d`):

* strain energy ``1/2 (E A / d) (w_{e+1} - w_e)^2``;
* kinetic energy ``1/4 rho A d (wdot_e^2 + wdot_{e+1}^2)`` (lumped) plus the Rayleigh-Love
  radial inertia ``1/2 (rho nu^2 Ip / d) (wdot_{e+1} - wdot_e)^2`` (eq. A.14; ``Ip`` the
  polar moment, which eq. 3.1 writes ``I``).

Dividing a node's row by its tributary length gives the thesis's difference scheme row for
row (B.8 interior, B.19 free end after eliminating the dummy node, B.27 at a joint of equal
spacing); unequal spacings keep the same energies, so the matrices stay symmetric and the
scheme conservative.  The discrete dispersion is
``omega^2 = c^2 s / (1 + nu^2 (Ip/A) s)``, ``s = 4/d^2 sin^2(k d / 2)``: second order.
"""

from __future__ import annotations

from collections.abc import Sequence

import attrs
import numpy as np
import scipy.sparse as sp

from .checks import positive
from .mesh1d import ChainMesh, chain_mesh, energy_matrix, first_difference, lump
from .sections import Material, Section

__all__ = ["RodSection", "Rod", "rod_matrices", "mesh_rod"]


@attrs.frozen
class RodSection:
    """A prismatic length of a rod: a cross-section of a material (SI units)."""

    name: str
    length: float = attrs.field(validator=positive)
    section: Section
    material: Material

    @property
    def mass(self) -> float:
        return self.material.rho * self.section.A * self.length

    @property
    def impedance(self) -> float:
        """Axial impedance E A / c (N s/m)."""
        return self.section.impedance(self.material)

    @property
    def wave_speed(self) -> float:
        return self.material.wave_speed


def rod_matrices(mesh: ChainMesh, EA: np.ndarray, rhoA: np.ndarray, rho_nu2_Ip: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``(M, K)`` of a Rayleigh-Love rod from per-element ``E A``, ``rho A`` and ``rho nu^2 Ip``.

    ``M`` = lumped ``rho A d / 2`` per node plus the radial-inertia energy; ``K`` the strain
    energy.  Pass zeros for ``rho_nu2_Ip`` for the elementary rod.
    """
    D = first_difference(mesh.n_nodes)
    d = mesh.d
    M = sp.diags(lump(mesh, rhoA)) + energy_matrix(D, rho_nu2_Ip / d)
    K = energy_matrix(D, EA / d)
    return M.tocsr(), K.tocsr()


@attrs.frozen(eq=False)
class Rod:
    """A chain of :class:`RodSection` on a :class:`~structural.mesh1d.ChainMesh`, with its
    matrices.  ``M``, ``K`` sparse; ``m_lumped`` the nodal masses; ``EA`` per element."""

    sections: tuple[RodSection, ...]
    mesh: ChainMesh
    M: sp.csr_matrix
    K: sp.csr_matrix
    m_lumped: np.ndarray
    EA: np.ndarray

    @property
    def n(self) -> int:
        return self.mesh.n_nodes

    @property
    def z(self) -> np.ndarray:
        return self.mesh.z

    @property
    def mass(self) -> float:
        return float(self.m_lumped.sum())

    def gravity_load(self, g: float) -> np.ndarray:
        """Nodal weights (N) for gravity ``g`` (m/s2) along +z."""
        return self.m_lumped * g

    def element_force(self, w: np.ndarray) -> np.ndarray:
        """Normal force per element from the strain, compression positive: ``E A (w_e - w_{e+1}) / d``."""
        return self.EA / self.mesh.d * (w[:-1] - w[1:])


def mesh_rod(sections: Sequence[RodSection], dz: float, radial_inertia: bool = True) -> Rod:
    """Mesh a chain of sections with target spacing ``dz`` and assemble its matrices."""
    sections = tuple(sections)
    mesh = chain_mesh([s.length for s in sections], dz)
    E = mesh.per_element([s.material.E for s in sections])
    A = mesh.per_element([s.section.A for s in sections])
    rho = mesh.per_element([s.material.rho for s in sections])
    nu2Ip = mesh.per_element([(s.material.nu**2 if radial_inertia else 0.0) * s.section.Ip for s in sections])
    EA = E * A
    rhoA = rho * A
    M, K = rod_matrices(mesh, EA, rhoA, rho * nu2Ip)
    return Rod(sections, mesh, M, K, lump(mesh, rhoA), EA)

