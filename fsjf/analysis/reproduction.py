"""Reproduction of the paper's Tables 3 and 4 (the "single" column: one state).

The state (Section 5.2.1): q = [-50, -170, 150, -60, 130, 170, 0] deg, the base at rest at
the origin and unrotated, m_0 = 100 kg, I_0 = diag(100) kg m^2, joint 1 passive, every
other joint active; Table 4 also locks joints 4 and 7 (at their angles in q).

Each row compares the printed value with ours in the paper form and in the exact form.
The verdicts are computed from the numbers at run time; the reasons below explain the
rows whose numbers disagree (see also the README section "Reproducing Tables 3 and 4").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.indices import INDEX_NAMES, index_terms, local_indices
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration

TABLE_Q_DEG = (-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0)
TABLE_BASE_MASS_KG = 100.0
TABLE_BASE_INERTIA_KG_M2 = (100.0, 100.0, 100.0)

#: Printed values: (single, local maximum, local minimum, global).
PAPER_TABLE3 = {
    "w_eA": (0.0016, 1.9130, 1.0320e-7, 0.0085),
    "w_pA": (0.1475, 1.6794, 0.0082, 0.1962),
    "w_bA": (8.8645e-10, 8.8645e-6, 7.4366e-16, 3.4419e-16),
    "eta_pA": (0.6014, 210.9814, 0.0165, 9.8958),
    "eta_bA": (0.0, 2.1145e-35, 0.0, 0.0),
    "eta_ptau": (0.0079, 1.6818e3, 2.1660e-4, 15.9581),
    "eta_btau": (0.0, 2.1145e-31, 0.0, 0.0),
    "eta_etau": (6.8770e-11, 1.7706e-5, 2.5938e-16, 4.2568e-15),
}
PAPER_TABLE4 = {
    "w_eA": (3.2168e-18, 8.4015e-16, 0.0, 7.4488e-35),
    "w_pA": (0.1338, 2.0813, 0.0025, 0.1471),
    "w_bA": (6.4487e-21, 7.3665e-18, 0.0, 3.7389e-40),
    "eta_pA": (0.5825, 145.4495, 0.0072, 8.0662),
    "eta_bA": (0.0, 1.2862e-36, 0.0, 0.0),
    "eta_ptau": (0.0078, 968.7484, 1.2646e-4, 13.3688),
    "eta_btau": (0.0, 1.0415e-31, 0.0, 0.0),
    "eta_etau": (3.9886e-26, 1.1401e-14, 5.7742e-30, 6.0911e-34),
}

#: Relative difference under which a printed value counts as reproduced.
MATCH_RTOL = 0.10
#: Values below this are "zero" (the paper sets values < 1e-40 to 0; rank-deficient
#: products of singular values land anywhere below ~1e-15).
NOISE_FLOOR = 1e-15

_EXACT_FIRST_ORDER = (
    "exact relation adds tau_P = 0 (joint 1's generalized momentum stays zero) to momentum "
    "conservation; the paper's minimum-norm J_bPA is a choice a free-swinging joint does not obey"
)
_EXACT_SECOND_ORDER = (
    "exact form is the true elimination of eq 56; eq 48 equates the real base acceleration "
    "with a minimum-norm solution, which is wrong unless the base is very heavy"
)
_RANK_DEFICIENT = "rank-deficient matrix: the printed value is rounding noise, ours is 0 or noise as well"
REASONS = {
    "table3": {
        "w_eA": (
            "not reproducible from Tables 1-2 with DESIGN.md's conventions (w_pA and eta_ptau, "
            "built on the same M and J_bPA, do match): the paper does not state J_eA's frames"
        ),
        "w_pA": _EXACT_FIRST_ORDER,
        "w_bA": (
            "paper form: printed value not reproducible (J_bA's smallest singular value is "
            "~2e-5, so the product is very sensitive); exact: joint 1's zero momentum forces "
            "omega_0 . z_1 = 0, so J_bA has rank 5 and the index is rounding noise"
        ),
        "eta_pA": (
            "printed value not reproducible with eq 49 as printed; the exact value (eq 56) "
            "differs again, since eq 48 is not physics"
        ),
        "eta_bA": (
            "eq 52 with one passive joint gives a rank-1 M_bA, so the index is 0 by "
            "construction; the exact M_bA has rank 5 (omega_0 . z_1 = 0)"
        ),
        "eta_ptau": _EXACT_SECOND_ORDER,
        "eta_btau": _RANK_DEFICIENT,
        "eta_etau": (
            "M_etau = J_eA M_tauA^-1 inherits w_eA's mismatch; the exact form uses the true "
            "ee acceleration (J_ee M^-1)"
        ),
    },
    "table4": {
        "w_eA": "4 active joints: J_eA is 6x4, so det(J J^T) = 0; the printed value is rounding noise",
        "w_pA": _EXACT_FIRST_ORDER,
        "w_bA": "4 active joints: J_bA is 6x4, so det(J J^T) = 0; the printed value is rounding noise",
        "eta_pA": (
            "printed value not reproducible with eq 49 as printed; the exact value (eq 56) "
            "differs again, since eq 48 is not physics"
        ),
        "eta_bA": "M_bA is 6x4 (and rank 1 by eq 52): 0 by construction",
        "eta_ptau": _EXACT_SECOND_ORDER,
        "eta_btau": "M_btau is 6x4: 0 by construction",
        "eta_etau": "M_etau is 6x4, so det(M M^T) = 0; the printed value is rounding noise",
    },
}

TABLES = {"table3": (PAPER_TABLE3, ()), "table4": (PAPER_TABLE4, (4, 7))}


@dataclass(frozen=True)
class ReproducedRow:
    """One index of a reproduced table.

    Attributes:
        name: index name.
        printed: the paper's single-state value.
        paper_form: ours, ``form="paper"``.
        exact_form: ours, ``form="exact"`` (``None`` where no exact first-order relation).
        paper_form_matches: the paper form reproduces the printed value (within
            :data:`MATCH_RTOL`, or both below :data:`NOISE_FLOOR`).
        exact_form_matches: the same for the exact form.
        reason: why they differ ('' where both match).
    """

    name: str
    printed: float
    paper_form: float | None
    exact_form: float | None
    paper_form_matches: bool
    exact_form_matches: bool
    reason: str

    def relative_difference(self, form: str = "paper") -> float | None:
        ours = self.paper_form if form == "paper" else self.exact_form
        if ours is None or self.printed == 0.0:
            return None
        return abs(ours - self.printed) / abs(self.printed)


def _matches(printed: float, ours: float | None) -> bool:
    if ours is None:
        return False
    if abs(printed) < NOISE_FLOOR and abs(ours) < NOISE_FLOOR:
        return True
    return printed != 0.0 and abs(ours - printed) <= MATCH_RTOL * abs(printed)


def reproduce_table(name: str) -> list[ReproducedRow]:
    """Rows of Table 3 (``"table3"``) or Table 4 (``"table4"``), single-state column."""
    if name not in TABLES:
        raise InvalidArgumentError("table", name, " or ".join(TABLES))
    printed_table, locked_joints = TABLES[name]
    q_deg = np.array(TABLE_Q_DEG)
    robot = load_robot(
        base_mass_kg=TABLE_BASE_MASS_KG,
        base_inertia_kg_m2=TABLE_BASE_INERTIA_KG_M2,
        locked={j: math.radians(q_deg[j - 1]) for j in locked_joints},
    )
    partition = Partition.for_robot(robot, passive=[1])
    q = make_configuration(robot, np.radians([q_deg[j - 1] for j in robot.joint_numbers]))
    terms = index_terms(robot, partition, q)  # one crba for both forms
    ours = {
        form: local_indices(robot, partition, q, form, terms=terms).values() for form in ("paper", "exact")
    }
    rows = []
    for index in INDEX_NAMES:
        printed = printed_table[index][0]
        pf, ef = ours["paper"][index], ours["exact"][index]
        pm, em = _matches(printed, pf), _matches(printed, ef)
        rows.append(ReproducedRow(index, printed, pf, ef, pm, em, "" if pm and em else REASONS[name][index]))
    return rows
