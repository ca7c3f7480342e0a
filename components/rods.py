"""Reusable finite-difference building blocks for Rayleigh-Love rods (axial motion).

Generic: nothing here knows about hammers or piles.  A rod is a chain of sections
(:class:`RodSection`: length, area, polar moment of area, material), discretised by
:func:`mesh_rod` into nodes along z (z down) with one uniform spacing per section
(``n_i = max(1, round(L_i / dz))`` elements of length ``L_i / n_i``).

Governing equation (thesis eq. 3.1 / 3.17 without loads, discretised as B.8):

    rho A w_tt - rho nu^2 J w_zztt - E A w_zz = rho A g

Discrete form used here (the "element" assembly of the same difference scheme):
for an element e of length d between nodes i and i+1,

* stiffness   ``k_e = E A_e / d``               couples w_i, w_i+1,
* lumped mass ``rho A_e d / 2``                  to each end node,
* Rayleigh-Love lateral inertia ``c_e = rho nu^2 J_e / d`` in the mass matrix with the
  same pattern as the stiffness (``[[1, -1], [-1, 1]] c_e``),
* gravity ``rho A_e d g / 2`` to each end node.

Dividing the row of an interior node by ``d`` gives eq. (B.8) exactly; the free end gives
(B.19) after the thesis's Gauss elimination (B.18) of the dummy node; an interface between
sections with equal spacing gives (B.27).  Sections of unequal spacing are handled by the
same assembly, which keeps the scheme conservative (a consistent energy, symmetric
matrices).  The mass matrix is tridiagonal, symmetric positive definite; the scheme is
second order in dz.

``J`` is the polar moment of area (J = I_x + I_y): the Rayleigh-Love correction is the
kinetic energy of the radial motion, ``(1/2) rho nu^2 J w_zt^2`` per unit length; the thesis
writes ``I`` for it.  The rod dispersion relation is then
``omega^2 = c^2 k^2 / (1 + nu^2 (J/A) k^2)``.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

__all__ = [
    "RodSection",
    "RodMesh",
    "mesh_rod",
    "solid_circle",
    "tube",
    "stable_step",
]


def solid_circle(area: float) -> tuple[float, float]:
    """(area, polar moment J) of a solid circular section of the given area."""
    return area, area * area / (2.0 * math.pi)


def tube(diameter: float, wall: float) -> tuple[float, float]:
    """(area, polar moment J) of a circular tube of outer ``diameter`` and ``wall`` thickness."""
    d_in = diameter - 2.0 * wall
    area = math.pi / 4.0 * (diameter**2 - d_in**2)
    polar = math.pi / 32.0 * (diameter**4 - d_in**4)
    return area, polar


@attrs.frozen
class RodSection:
    """One prismatic section of a rod: length (m), area (m2), polar moment J (m4), material."""

    name: str
    length: float
    area: float
    polar: float
    E: float
    rho: float
    nu: float

    @property
    def mass(self) -> float:
        return self.rho * self.area * self.length

    @property
    def impedance(self) -> float:
        """Axial impedance EA/c = A sqrt(E rho) (N.s/m)."""
        return self.area * math.sqrt(self.E * self.rho)

    @property
    def wave_speed(self) -> float:
        return math.sqrt(self.E / self.rho)


@attrs.frozen(eq=False)
class RodMesh:
    """The discretised rod: node positions, element properties, and assembled matrices.

    ``z`` holds the node positions measured from the rod top (z down); ``section_nodes``
    the index of the first and last node of each section.  Matrices are dense (small
    rods); ``M`` is the tridiagonal consistent Rayleigh-Love mass, ``K`` the stiffness,
    ``f_gravity`` the nodal weight vector for a unit gravity multiplier (multiply by g).
    """

    sections: tuple[RodSection, ...]
    z: np.ndarray
    d: np.ndarray  # element lengths
    k: np.ndarray  # element stiffness EA/d
    c: np.ndarray  # element Rayleigh-Love inertia rho nu^2 J / d
    m_lumped: np.ndarray  # lumped nodal masses rho A d / 2 summed
    section_nodes: tuple[tuple[int, int], ...]

    @property
    def n(self) -> int:
        return int(self.z.size)

    @property
    def mass(self) -> float:
        return float(self.m_lumped.sum())

    def mass_matrix(self) -> np.ndarray:
        M = np.diag(self.m_lumped.astype(float))
        _add_chain(M, self.c)
        return M

    def stiffness_matrix(self) -> np.ndarray:
        K = np.zeros((self.n, self.n))
        _add_chain(K, self.k)
        return K

    def gravity_load(self, g: float) -> np.ndarray:
        """Nodal weights (N) for gravity g (m/s2), z down."""
        return self.m_lumped * g

    def element_force(self, w: np.ndarray) -> np.ndarray:
        """Static part of the normal force per element, compression positive: k_e (w_i - w_i+1)."""
        return self.k * (w[:-1] - w[1:])


def _add_chain(A: np.ndarray, e: np.ndarray) -> None:
    i = np.arange(e.size)
    A[i, i] += e
    A[i + 1, i + 1] += e
    A[i, i + 1] -= e
    A[i + 1, i] -= e


def mesh_rod(sections: tuple[RodSection, ...] | list[RodSection], dz: float) -> RodMesh:
    """Discretise a chain of sections with target spacing ``dz`` (see the module docstring)."""
    if not sections:
        raise ValueError("mesh_rod: a rod needs at least one section")
    if not (math.isfinite(dz) and dz > 0):
        raise ValueError(f"mesh_rod: dz = {dz!r} m; expected a finite value > 0")
    zs = [0.0]
    ds: list[float] = []
    ks: list[float] = []
    cs: list[float] = []
    bounds = []
    node = 0
    z0 = 0.0
    for s in sections:
        n_el = max(1, int(round(s.length / dz)))
        d = s.length / n_el
        bounds.append((node, node + n_el))
        for j in range(n_el):
            zs.append(z0 + (j + 1) * d)
            ds.append(d)
            ks.append(s.E * s.area / d)
            cs.append(s.rho * s.nu**2 * s.polar / d)
        node += n_el
        z0 += s.length
        zs[-1] = z0
    d_arr = np.array(ds)
    m = np.zeros(len(zs))
    rho_a = np.concatenate([[s.rho * s.area] * max(1, int(round(s.length / dz))) for s in sections])
    m[:-1] += rho_a * d_arr / 2.0
    m[1:] += rho_a * d_arr / 2.0
    return RodMesh(
        sections=tuple(sections),
        z=np.array(zs),
        d=d_arr,
        k=np.array(ks),
        c=np.array(cs),
        m_lumped=m,
        section_nodes=tuple(bounds),
    )


def stable_step(M: np.ndarray, K: np.ndarray) -> float:
    """Central-difference (leapfrog) stability limit ``2 / omega_max`` of ``M a + K w = f``."""
    from scipy.linalg import eigh

    top = eigh(K, M, eigvals_only=True, subset_by_index=[K.shape[0] - 1, K.shape[0] - 1])[0]
    if top <= 0:
        return math.inf
    return 2.0 / math.sqrt(top)
