"""One body's 10 inertial parameters: pseudo-inertia, physical consistency, frame changes.

``p = [m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` (10,), Pinocchio's
``toDynamicParameters()`` order: mass m [kg], first moment ``h = m c`` [kg m] (c the centroid),
rotational inertia ``Ibar`` about the frame origin, frame axes [kg m^2].

Pseudo-inertia (Wensing, Kim and Slotine, "Linear matrix inequalities for physically
consistent inertial parameter identification", RA-L 2017)::

    J = [[Sigma, h], [h^T, m]]   (4, 4) [kg, kg m, kg m^2],   Sigma = tr(Ibar)/2 1 - Ibar,

``J = int [r; 1] [r; 1]^T dm`` for a real mass distribution, so a body is *physically
consistent* iff ``J >= 0`` (PSD) and ``m > 0``: that implies Ibar's triangle inequalities
about the centroid (``Sigma_c = int r r^T dm >= 0``).  Every PSD ``J`` is ``U U^T`` with U
upper triangular, so the 10 entries of U parametrize the consistent bodies without constraint
(:func:`from_cholesky_factor`), the boundary (singular J: flat, thin or point bodies)
included.  Pinocchio's log-Cholesky parameters (``pin.LogCholeskyParameters``: U's diagonal as
exponentials) reach that boundary only at infinity, where a constrained fit's optimum
typically lies (tried: 0.1 to 0.7 s a fit, and overflow); hence the plain factor.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def inertia_matrix(p: np.ndarray) -> np.ndarray:
    """(3, 3) ``Ibar`` (about the frame origin) from a parameter vector ``p`` (10,)."""
    return np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])


def cross_square(c: np.ndarray) -> np.ndarray:
    """(3, 3) ``[c]x^T [c]x = |c|^2 1 - c c^T`` (the parallel-axis term per unit mass) [m^2]."""
    return float(c @ c) * np.eye(3) - np.outer(c, c)


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    """(4, 4) the pseudo-inertia J of ``p`` (10,) (module docstring)."""
    ibar = inertia_matrix(p)
    out = np.empty((4, 4))
    out[:3, :3] = 0.5 * np.trace(ibar) * np.eye(3) - ibar
    out[:3, 3] = out[3, :3] = p[1:4]
    out[3, 3] = p[0]
    return out


def from_pseudo_inertia(j: np.ndarray) -> np.ndarray:
    """(10,) the parameter vector of a pseudo-inertia ``j`` (4, 4) (inverse of :func:`pseudo_inertia`)."""
    sigma = 0.5 * (j[:3, :3] + j[:3, :3].T)
    ibar = np.trace(sigma) * np.eye(3) - sigma
    h = 0.5 * (j[:3, 3] + j[3, :3])
    return np.array([j[3, 3], *h, ibar[0, 0], ibar[0, 1], ibar[1, 1], ibar[0, 2], ibar[1, 2], ibar[2, 2]])


#: Rounding allowance of :func:`is_consistent`: J's smallest eigenvalue may be this much below
#: zero, relative to its largest (a body on the boundary, from a constrained fit, rounds to
#: about -1e-16 of it).
CONSISTENCY_RTOL = 1e-12


def is_consistent(p: np.ndarray) -> bool:
    """True when ``p`` (10,) is a physical body: ``m > 0`` and its pseudo-inertia PSD (within
    :data:`CONSISTENCY_RTOL`)."""
    values = np.linalg.eigvalsh(pseudo_inertia(p))
    return bool(p[0] > 0.0 and values[0] >= -CONSISTENCY_RTOL * max(values[-1], 0.0))


def centroidal(p: np.ndarray) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """``(m [kg], c (3,) [m], I_c (3, 3) about the centroid [kg m^2])`` of ``p`` (10,), frame axes;
    ``c`` and ``I_c`` are ``None`` when ``m <= 0`` (no centroid)."""
    mass = float(p[0])
    if not mass > 0.0:
        return mass, None, None
    c = p[1:4] / mass
    return mass, c, inertia_matrix(p) - mass * cross_square(c)


def change_frame_matrix(placement: pin.SE3) -> np.ndarray:
    """(10, 10) ``T`` with ``T @ p_A = p_B``: the parameters in frame B of a body given in frame
    A, ``placement`` = B's pose in A (``aMb``); the same as
    ``aMb.actInv(pin.Inertia.FromDynamicParameters(p_A)).toDynamicParameters()``, but linear,
    so it applies to non-physical vectors (differences) and to covariances (``T C T^T``).

    With ``aMb = (R, t)``: ``m_B = m``; ``h_B = R^T (h - m t)``;
    ``Ibar_B = R^T (Ibar + [h]x [t]x + [t]x [h]x - m [t]x [t]x) R``.
    """
    rot, t = placement.rotation, placement.translation
    tx = _skew(t)
    out = np.empty((10, 10))
    for k in range(10):
        e = np.zeros(10)
        e[k] = 1.0
        m, h = e[0], e[1:4]
        hx = _skew(h)
        ibar = rot.T @ (inertia_matrix(e) + hx @ tx + tx @ hx - m * tx @ tx) @ rot
        out[:, k] = [
            m,
            *(rot.T @ (h - m * t)),
            ibar[0, 0],
            ibar[0, 1],
            ibar[1, 1],
            ibar[0, 2],
            ibar[1, 2],
            ibar[2, 2],
        ]
    return out


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _length_scale(length_m: float) -> np.ndarray:
    """(4,) the diagonal of ``S = diag(1/L, 1/L, 1/L, 1)``, which makes J's entries all kg."""
    return np.array([1.0 / length_m] * 3 + [1.0])


def projected(p: np.ndarray, length_m: float, floor: float = 1e-6) -> np.ndarray:
    """(10,) a consistent body near ``p`` (10,): its pseudo-inertia, made dimensionless with the
    body's typical length ``length_m`` [m] (``S J S``, ``S = diag(1/L, 1/L, 1/L, 1)``), with
    eigenvalues raised to at least ``floor`` times the largest (the nearest PD matrix in the
    scaled Frobenius norm, kept strictly PD for :func:`cholesky_factor`).  A body without a
    positive eigenvalue becomes a uniform ball-like body of mass 1 kg and size ``length_m``."""
    s = _length_scale(length_m)
    js = s[:, None] * pseudo_inertia(p) * s[None, :]
    values, vectors = np.linalg.eigh(js)
    if not values[-1] > 0.0:
        return from_pseudo_inertia(np.diag([length_m**2 / 3.0] * 3 + [1.0]))
    values = np.maximum(values, floor * values[-1])
    return from_pseudo_inertia((vectors * values) @ vectors.T / (s[:, None] * s[None, :]))


#: The 10 entries (row, column) of an upper-triangular 4x4 factor, in the order used here.
FACTOR_ENTRIES = tuple((a, b) for a in range(4) for b in range(a, 4))
_ROWS = np.array([a for a, _ in FACTOR_ENTRIES])
_COLS = np.array([b for _, b in FACTOR_ENTRIES])


def cholesky_factor(p: np.ndarray, length_m: float) -> np.ndarray:
    """(10,) the upper-triangular factor U of the scaled pseudo-inertia ``S J S = U U^T``
    (``S = diag(1/L, 1/L, 1/L, 1)``, L = ``length_m`` [m], so U's entries are all sqrt(kg)),
    entries in :data:`FACTOR_ENTRIES` order; ``J`` must be PD (e.g. from :func:`projected`)."""
    s = _length_scale(length_m)
    js = s[:, None] * pseudo_inertia(p) * s[None, :]
    u = np.linalg.cholesky(js[::-1, ::-1])[::-1, ::-1]  # upper triangular, U U^T = S J S
    return u[_ROWS, _COLS]


def _from_pseudo_inertia_map() -> np.ndarray:
    """(10, 16) the linear map ``vec(J) -> p`` of :func:`from_pseudo_inertia` (row-major vec)."""
    return np.stack([from_pseudo_inertia(e.reshape(4, 4)) for e in np.eye(16)], axis=1)


_J_TO_P = _from_pseudo_inertia_map()
_UNIT_FACTORS = np.zeros((10, 4, 4))
_UNIT_FACTORS[np.arange(10), _ROWS, _COLS] = 1.0


def from_cholesky_factor(x: np.ndarray, length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``(p (10,), dp/dx (10, 10))`` of the body whose scaled pseudo-inertia is ``U U^T``, U the
    upper-triangular factor with entries ``x`` (10,) (:func:`cholesky_factor`).  Every x gives a
    body with PSD J, singular ones (on the boundary of the consistent set) included."""
    s_inv = 1.0 / _length_scale(length_m)
    v = np.zeros((4, 4))
    v[_ROWS, _COLS] = x
    v = s_inv[:, None] * v  # J = S^-1 U U^T S^-1 = V V^T
    dv = s_inv[None, :, None] * _UNIT_FACTORS  # (10, 4, 4): dV / dx_k
    dj = dv @ v.T
    dj = dj + np.swapaxes(dj, 1, 2)
    return _J_TO_P @ (v @ v.T).ravel(), _J_TO_P @ dj.reshape(10, 16).T


__all__ = [
    "CONSISTENCY_RTOL",
    "FACTOR_ENTRIES",
    "centroidal",
    "change_frame_matrix",
    "cholesky_factor",
    "cross_square",
    "from_cholesky_factor",
    "from_pseudo_inertia",
    "inertia_matrix",
    "is_consistent",
    "projected",
    "pseudo_inertia",
]
