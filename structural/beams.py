"""Beams in one bending plane, assembled from their energies.

Rayleigh beam, finite differences (thesis "Structural vibrations induced by pile driving",
eq. 3.7-3.16, Appendix B): one lateral displacement per node of a uniform mesh,

* bending energy ``1/2 sum_n EI_n kappa_n^2 dz`` over the interior nodes, ``kappa_n`` the
  central second difference (B.4), ``EI_n`` the mean of the two adjacent elements (so a
  joint of two sections takes the mean); with free ends (eq. 3.11, 3.16) this is the
  dummy-node scheme with ``M = Q = 0`` at the ends;
* rotary inertia ``1/2 sum_e (rho I_e / d) (udot_{e+1} - udot_e)^2`` (eq. A.30);
* lumped translational mass, to which callers add what rides along (added water mass, a
  rigid body on a node).

Timoshenko beam, finite elements: two nodes, ``(u, theta)`` per node, the shear-flexible
stiffness with ``Phi = 12 EI / (kappa G A L^2)`` that is exact for end loads, and a
lumped mass (``rho A L / 2`` and ``rho I L / 2`` per node).  For frames
(:mod:`structural.frame` builds its 3D element on the same energies).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .mesh1d import ChainMesh, energy_matrix, first_difference, lump, second_difference

__all__ = ["rayleigh_beam_matrices", "timoshenko_element", "timoshenko_beam_matrices"]


def rayleigh_beam_matrices(mesh: ChainMesh, EI: np.ndarray, rhoA: np.ndarray, rhoI: np.ndarray,
                           nodal_mass: np.ndarray | None = None) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``(M, K)`` of a free-free Rayleigh beam on a uniform mesh from per-element ``EI``,
    ``rho A`` and ``rho I`` (zeros for Euler-Bernoulli); ``nodal_mass`` adds to the lumped
    translational masses (added water mass)."""
    n = mesh.n_nodes
    dz = float(mesh.d[0])
    if n < 3 or np.any(np.abs(mesh.d - dz) > 1e-12 * dz):
        raise ValueError(f"rayleigh_beam_matrices: needs a uniform mesh of >= 2 elements (got {n - 1})")
    D = first_difference(n)
    m = lump(mesh, rhoA) if nodal_mass is None else lump(mesh, rhoA) + nodal_mass
    M = sp.diags(m) + energy_matrix(D, rhoI / dz)
    EI_n = 0.5 * (EI[:-1] + EI[1:])  # interior nodes 1 .. n-2
    K = energy_matrix(second_difference(n, dz), EI_n * dz)
    return M.tocsr(), K.tocsr()


def timoshenko_element(EI: float, kGA: float, L: float, rhoA: float = 0.0, rhoI: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """4x4 stiffness and lumped mass of a Timoshenko element, DOFs ``(u1, theta1, u2, theta2)``.

    ``theta`` is the section rotation, positive with ``du/dx`` (bending deflection).
    """
    phi = 12.0 * EI / (kGA * L * L)
    c = EI / ((1.0 + phi) * L**3)
    K = c * np.array([
        [12.0, 6.0 * L, -12.0, 6.0 * L],
        [6.0 * L, (4.0 + phi) * L * L, -6.0 * L, (2.0 - phi) * L * L],
        [-12.0, -6.0 * L, 12.0, -6.0 * L],
        [6.0 * L, (2.0 - phi) * L * L, -6.0 * L, (4.0 + phi) * L * L],
    ])
    M = np.diag([rhoA * L / 2, rhoI * L / 2, rhoA * L / 2, rhoI * L / 2])
    return K, M


def timoshenko_beam_matrices(mesh: ChainMesh, EI: np.ndarray, kGA: np.ndarray, rhoA: np.ndarray, rhoI: np.ndarray) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``(M, K)`` of a chain of Timoshenko elements; DOF ``2 i`` is ``u_i``, ``2 i + 1`` ``theta_i``."""
    rows, cols, kv, mv = [], [], [], []
    for e in range(mesh.n_elements):
        Ke, Me = timoshenko_element(float(EI[e]), float(kGA[e]), float(mesh.d[e]), float(rhoA[e]), float(rhoI[e]))
        dofs = np.arange(2 * e, 2 * e + 4)
        r, c = np.meshgrid(dofs, dofs, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
        kv.append(Ke.ravel())
        mv.append(Me.ravel())
    n = 2 * mesh.n_nodes
    idx = (np.concatenate(rows), np.concatenate(cols))
    K = sp.csr_matrix((np.concatenate(kv), idx), shape=(n, n))
    M = sp.csr_matrix((np.concatenate(mv), idx), shape=(n, n))
    return M, K
