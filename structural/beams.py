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

The shear-flexible (Timoshenko) beam element is the frame element of
:mod:`structural.frame` (one element for frames and members alike).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .mesh1d import ChainMesh, energy_matrix, first_difference, lump, second_difference

__all__ = ["rayleigh_beam_matrices"]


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
