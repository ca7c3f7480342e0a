"""3D frames of shear-deformable beams joining rigid bodies: element, mesh and assembly apart.

Thesis "Structural vibrations induced by pile driving", section 3.5 (eq. 3.64-3.69) and
Appendix C.1-C.5.  Global DOFs per node: ``ux, uy, uz, rx, ry, rz`` (translations, then
rotations by the right-hand rule).  Element-local axes: x along the member, y and z across
(:mod:`structural.sections` names the section properties accordingly).

Element (12 DOF, :func:`beam_matrices`)
    * axial, Rayleigh-Love (eq. 3.64): linear shape functions; stiffness ``EA/L``; mass
      ``rho A L/6 [[2,1],[1,2]]`` plus the lateral-contraction inertia
      ``rho nu^2 Ip / L [[1,-1],[-1,1]]`` (the kinetic energy ``1/2 rho nu^2 Ip (du_t/dx)^2``);
    * bending in x-y (v, rz; eq. 3.67-3.68) and in x-z (w, ry; eq. 3.65-3.66), Timoshenko:
      the exact shear-deformable two-node element (Przemieniecki's stiffness with
      ``phi = 12 EI / (kappa G A L^2)``; Friedman and Kosmatka's consistent mass from the same
      interdependent shape functions, translational and rotary parts).  It is exact in
      statics for end loads, so one element reproduces a cantilever's
      ``P L^3/(3EI) + P L/(kappa G A)``.  Shear along y (x-y bending about z, ``Iz``) uses
      ``kappa_y``; shear along z (``Iy``) uses ``kappa_z``;
    * torsion, St Venant: ``GJ/L`` with linear shape functions and mass ``rho Ip L/6``;
    * flange-bending (warping) torsion (eq. 3.69, C.22-C.26, C.41) is a separate, member-level
      term (:func:`warping_matrix`): the flanges are welded to the conductors' ring stiffeners,
      so the twist rate vanishes at both member ends, and with the thesis's cubic
      (zero-slope) twist shape the member gains ``12 E Cw / L^3`` between its end twists
      (``Cw = I_fl h^2/2``, the thesis's ``6 E I_fl h^2 / L^3``).  Added once per member, not
      per element, so it does not grow with the subdivision.

Orientation (C.3, :func:`rotation`)
    Local x from end i to end j; local z in the plane of x and a reference vector (like
    OpenSees' ``vecxz``), local y = z cross x.  Default reference: global z (for a
    horizontal girder the web is then vertical, the strong axis ``Iy`` horizontal); global x
    for members along z.

Offsets (C.4, :func:`offset_matrix`)
    An element end sits at ``p_node + o``; the node is the centre of a rigid body, so the end
    moves with ``u_end = u_node + theta_node x o``, ``theta_end = theta_node``.  The element's
    matrices are transformed exactly, ``T^T K T``; no stiff springs.

Rigid bodies (:func:`rigid_body_mass`) carry mass and rotary inertia at their node;
supports fix chosen DOFs (pinned: the three translations).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import attrs
import numpy as np
import scipy.sparse as sp

from .checks import SpecError
from .sections import Material, Section

__all__ = [
    "beam_matrices",
    "warping_matrix",
    "rotation",
    "transformation",
    "offset_matrix",
    "rigid_body_mass",
    "Element",
    "Mesh",
    "FrameMatrices",
    "assemble",
    "pinned",
    "free_dofs",
    "element_global",
    "subdivide",
]

DOF_PER_NODE = 6


def _bending(L: float, EI: float, rhoA: float, rhoI: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of Timoshenko bending, DOFs (v1, t1, v2, t2), t = dv/dx."""
    c = EI / ((1.0 + phi) * L**3)
    k = c * np.array([
        [12.0, 6 * L, -12.0, 6 * L],
        [6 * L, (4 + phi) * L * L, -6 * L, (2 - phi) * L * L],
        [-12.0, -6 * L, 12.0, -6 * L],
        [6 * L, (2 - phi) * L * L, -6 * L, (4 + phi) * L * L],
    ])
    p = phi
    # translational inertia rho A (Friedman and Kosmatka 1993)
    a = rhoA * L / (1.0 + p) ** 2
    m11 = 13 / 35 + 7 / 10 * p + p * p / 3
    m12 = (11 / 210 + 11 / 120 * p + p * p / 24) * L
    m13 = 9 / 70 + 3 / 10 * p + p * p / 6
    m14 = -(13 / 420 + 3 / 40 * p + p * p / 24) * L
    m22 = (1 / 105 + p / 60 + p * p / 120) * L * L
    m24 = -(1 / 140 + p / 60 + p * p / 120) * L * L
    mt = a * np.array([
        [m11, m12, m13, m14],
        [m12, m22, -m14, m24],
        [m13, -m14, m11, -m12],
        [m14, m24, -m12, m22],
    ])
    # rotary inertia rho I
    b = rhoI / ((1.0 + p) ** 2 * L)
    r11 = 6 / 5
    r12 = (1 / 10 - p / 2) * L
    r22 = (2 / 15 + p / 6 + p * p / 3) * L * L
    r24 = (-1 / 30 - p / 6 + p * p / 6) * L * L
    mr = b * np.array([
        [r11, r12, -r11, r12],
        [r12, r22, -r12, r24],
        [-r11, -r12, r11, -r12],
        [r12, r24, -r12, r22],
    ])
    return k, mt + mr


def beam_matrices(L: float, section: Section, material: Material, *, rayleigh_love: bool = True,
                  rotary_inertia: bool = True, shear: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Local 12x12 stiffness and consistent mass of one element of length ``L`` (m).

    DOF order ``u1 v1 w1 tx1 ty1 tz1 u2 v2 w2 tx2 ty2 tz2`` in the element axes.
    ``rayleigh_love`` switches the axial lateral-contraction inertia (eq. 3.64) and
    ``rotary_inertia`` the bending rotary inertia (Timoshenko's ``rho I``) and ``shear`` the
    shear deformation (off: ``phi = 0``, Rayleigh or, without rotary inertia, Euler-Bernoulli
    beams); all on by default.
    """
    if not (math.isfinite(L) and L > 0):
        raise SpecError(f"beam_matrices: L = {L!r} m; expected a finite number > 0")
    E, G, rho, nu = material.E, material.G, material.rho, material.nu
    A = section.A
    K = np.zeros((12, 12))
    M = np.zeros((12, 12))
    ax = np.array([[1.0, -1.0], [-1.0, 1.0]])
    two = np.array([[2.0, 1.0], [1.0, 2.0]])
    i = np.ix_([0, 6], [0, 6])
    K[i] = E * A / L * ax
    M[i] = rho * A * L / 6 * two + (rho * nu * nu * section.Ip / L * ax if rayleigh_love else 0.0)
    i = np.ix_([3, 9], [3, 9])
    K[i] = G * section.J / L * ax
    M[i] = rho * section.Ip * L / 6 * two
    # x-y plane: v with rz = dv/dx; shear along y
    on = 1.0 if shear else 0.0
    phi_y = on * 12 * E * section.Iz / (section.kappa_y * G * A * L * L)
    k, m = _bending(L, E * section.Iz, rho * A, rho * section.Iz if rotary_inertia else 0.0, phi_y)
    i = np.ix_([1, 5, 7, 11], [1, 5, 7, 11])
    K[i] = k
    M[i] = m
    # x-z plane: w with ry = -dw/dx; shear along z
    phi_z = on * 12 * E * section.Iy / (section.kappa_z * G * A * L * L)
    k, m = _bending(L, E * section.Iy, rho * A, rho * section.Iy if rotary_inertia else 0.0, phi_z)
    s = np.array([1.0, -1.0, 1.0, -1.0])
    i = np.ix_([2, 4, 8, 10], [2, 4, 8, 10])
    K[i] = s[:, None] * k * s[None, :]
    M[i] = s[:, None] * m * s[None, :]
    return K, M


def warping_matrix(L: float, section: Section, material: Material) -> np.ndarray:
    """Local 12x12 flange-bending torsion stiffness of a whole member of clear length ``L``.

    ``12 E Cw / L^3`` between the end twists (eq. C.41's warping part); see the module notes.
    """
    K = np.zeros((12, 12))
    K[np.ix_([3, 9], [3, 9])] = 12 * material.E * section.Cw / L**3 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return K


def rotation(p_i: np.ndarray, p_j: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """3x3 matrix whose rows are the element's local x, y, z axes in global coordinates."""
    d = np.asarray(p_j, float) - np.asarray(p_i, float)
    L = float(np.linalg.norm(d))
    if L == 0:
        raise SpecError("rotation: element of zero length")
    ex = d / L
    if ref is None:
        ref = np.array([0.0, 0.0, 1.0]) if abs(ex[2]) < 0.999 else np.array([1.0, 0.0, 0.0])
    ref = np.asarray(ref, float)
    ey = np.cross(ref, ex)
    n = float(np.linalg.norm(ey))
    if n < 1e-9 * float(np.linalg.norm(ref)) or n == 0:
        raise SpecError(f"rotation: reference vector {ref.tolist()} is parallel to the element axis {ex.tolist()}")
    ey /= n
    ez = np.cross(ex, ey)
    return np.vstack([ex, ey, ez])


def transformation(R: np.ndarray) -> np.ndarray:
    """12x12 global-to-local transformation ``blockdiag(R, R, R, R)`` (C.46-C.47 in 3D)."""
    T = np.zeros((12, 12))
    for b in range(4):
        T[3 * b:3 * b + 3, 3 * b:3 * b + 3] = R
    return T


def _skew(o: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -o[2], o[1]], [o[2], 0.0, -o[0]], [-o[1], o[0], 0.0]])


def offset_matrix(o_i: np.ndarray, o_j: np.ndarray) -> np.ndarray:
    """12x12 rigid-link map from node DOFs to element-end DOFs (C.51-C.52, exact in 3D).

    ``u_end = u_node + theta x o = u_node - skew(o) theta``.
    """
    T = np.eye(12)
    T[0:3, 3:6] = -_skew(np.asarray(o_i, float))
    T[6:9, 9:12] = -_skew(np.asarray(o_j, float))
    return T


def rigid_body_mass(mass: float, inertia: Sequence[float] | np.ndarray) -> np.ndarray:
    """6x6 mass matrix of a rigid body whose centre of mass is its node.

    ``inertia``: three principal moments about global x, y, z (kg m2), or a 3x3 tensor.
    """
    Mb = np.zeros((6, 6))
    Mb[:3, :3] = mass * np.eye(3)
    I = np.asarray(inertia, float)  # noqa: E741
    Mb[3:, 3:] = np.diag(I) if I.shape == (3,) else I
    return Mb


@attrs.frozen
class Element:
    """One beam element between mesh nodes ``i`` and ``j`` with end offsets (global, m)."""

    i: int
    j: int
    section: Section
    offset_i: tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset_j: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ref: tuple[float, float, float] | None = None
    #: True: this entry is a member's flange-bending torsion term (stiffness only), not a beam element
    warping: bool = False
    member: str = ""


@attrs.frozen
class Mesh:
    """Node coordinates (n, 3), node names, elements, rigid bodies and fixed DOFs."""

    coords: np.ndarray
    names: tuple[str, ...]
    elements: tuple[Element, ...]
    bodies: dict = attrs.field(factory=dict)  # node index -> 6x6 mass matrix
    fixed: tuple[int, ...] = ()  # global DOF indices held at zero

    @property
    def n_nodes(self) -> int:
        return len(self.coords)

    @property
    def n_dof(self) -> int:
        return DOF_PER_NODE * self.n_nodes

    def node(self, name: str) -> int:
        return self.names.index(name)

    def element_geometry(self, e: Element) -> tuple[np.ndarray, float]:
        """Rotation matrix and clear length of an element (between its offset ends)."""
        a = self.coords[e.i] + np.asarray(e.offset_i)
        b = self.coords[e.j] + np.asarray(e.offset_j)
        return rotation(a, b, None if e.ref is None else np.asarray(e.ref)), float(np.linalg.norm(b - a))


def element_global(mesh: Mesh, e: Element, material: Material, **options: bool) -> tuple[np.ndarray, np.ndarray]:
    """Element stiffness and mass in the global node DOFs (rotation and offsets applied)."""
    R, L = mesh.element_geometry(e)
    if e.warping:
        k = warping_matrix(L, e.section, material)
        m = np.zeros((12, 12))
    else:
        k, m = beam_matrices(L, e.section, material, **options)
    T = transformation(R) @ offset_matrix(e.offset_i, e.offset_j)
    return T.T @ k @ T, T.T @ m @ T


@attrs.frozen
class FrameMatrices:
    """Sparse global mass and stiffness (all DOFs, supports not yet applied)."""

    M: sp.csr_matrix
    K: sp.csr_matrix


def assemble(mesh: Mesh, material: Material, **options: bool) -> FrameMatrices:
    """Global sparse ``M`` and ``K`` from the elements and rigid bodies of ``mesh``."""
    rows, cols, kv, mv = [], [], [], []
    for e in mesh.elements:
        k, m = element_global(mesh, e, material, **options)
        dofs = np.r_[DOF_PER_NODE * e.i + np.arange(6), DOF_PER_NODE * e.j + np.arange(6)]
        r, c = np.meshgrid(dofs, dofs, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
        kv.append(k.ravel())
        mv.append(m.ravel())
    for n, mb in mesh.bodies.items():
        dofs = DOF_PER_NODE * n + np.arange(6)
        r, c = np.meshgrid(dofs, dofs, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
        kv.append(np.zeros(36))
        mv.append(np.asarray(mb, float).ravel())
    rows_a, cols_a = np.concatenate(rows), np.concatenate(cols)
    shape = (mesh.n_dof, mesh.n_dof)
    K = sp.csr_matrix((np.concatenate(kv), (rows_a, cols_a)), shape=shape)
    M = sp.csr_matrix((np.concatenate(mv), (rows_a, cols_a)), shape=shape)
    # exact symmetry (the triple products are symmetric only to round-off)
    return FrameMatrices(M=((M + M.T) * 0.5).tocsr(), K=((K + K.T) * 0.5).tocsr())


def pinned(node: int) -> tuple[int, ...]:
    """The DOFs a pin holds: the three translations of ``node``."""
    return tuple(DOF_PER_NODE * node + np.arange(3))


def free_dofs(mesh: Mesh) -> np.ndarray:
    """Indices of the DOFs not held by supports."""
    keep = np.ones(mesh.n_dof, bool)
    keep[list(mesh.fixed)] = False
    return np.nonzero(keep)[0]


def subdivide(p_a: np.ndarray, p_b: np.ndarray, n: int) -> np.ndarray:
    """The ``n - 1`` interior points dividing the segment a-b into ``n`` equal parts (C.5 step 4)."""
    t = np.arange(1, n) / n
    return np.asarray(p_a, float)[None, :] * (1 - t)[:, None] + np.asarray(p_b, float)[None, :] * t[:, None]
