"""S-N curves of DNV-RP-C203 as data, with the thickness correction and Miner's sum.

Source: DNV-RP-C203 *Fatigue design of offshore steel structures* (DNV GL, editions 2011 and
2016), Table 2-1 (in air) and Table 2-2 (in seawater with cathodic protection); the figures
below are the ones gathered in the project's REFERENCE.md and cross-checked here:

    log10 N = log10 a - m log10(dsigma (t / t_ref)^k),   dsigma in MPa, t_ref = 25 mm,

with slope m1 up to the knee (N = 1e7 in air, N = 1e6 in seawater with cathodic protection)
and m2 = 5 beyond it. The correction (t / t_ref)^k applies only when t > t_ref.

Internal consistency (checked by ``test/model/test_sn_curves.py``): the knee stress computed
from the first slope, 10^((log a1 - log N_knee) / m1), and from the second slope,
10^((log a2 - log N_knee) / m2), agree to within 0.1 % for every row (the table's three
decimals in log a allow 0.001 / m in log10 stress, i.e. <= 0.08 %). The seawater rows share
log a2 with the air rows, as in the standard. These rows were not re-read against the
standard's own pages here (no copy of the standard was at hand): treat them as the project's
defaults and check them against the edition your project is bound to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import SN_CURVE_NAMES, SN_ENVIRONMENTS

#: Reference thickness of the thickness correction [m] (DNV-RP-C203 section 2.4.3).
REFERENCE_THICKNESS = 0.025
#: Cycle count at the knee of the two-slope curves [-]: in air / in seawater with CP.
KNEE_CYCLES = {"air": 1.0e7, "seawater_cp": 1.0e6}
#: Environments in the table.
#: Environments (the case schema's list).
ENVIRONMENTS = SN_ENVIRONMENTS

#: DNV-RP-C203 Tables 2-1 / 2-2: curve -> (m1, log a1 in air, log a1 in seawater + CP,
#: log a2 (m2 = 5, both environments), thickness exponent k).
_TABLE: dict[str, tuple[float, float, float, float, float]] = {
    "B1": (4.0, 15.117, 14.917, 17.146, 0.00),
    "C": (3.0, 12.592, 12.192, 16.320, 0.05),
    "D": (3.0, 12.164, 11.764, 15.606, 0.20),
    "E": (3.0, 12.010, 11.610, 15.350, 0.20),
    "F": (3.0, 11.855, 11.455, 15.091, 0.25),
    "F1": (3.0, 11.699, 11.299, 14.832, 0.25),
    "F3": (3.0, 11.546, 11.146, 14.576, 0.25),
}
#: Slope beyond the knee [-] (every curve of the table).
SECOND_SLOPE = 5.0
#: Curve names in the table (the case schema's list, in its order).
CURVE_NAMES = SN_CURVE_NAMES
if set(_TABLE) != set(CURVE_NAMES):  # the schema validates names against this table
    raise ImportError("the S-N table and drillriser_ros.case.schema.SN_CURVE_NAMES differ")


@dataclass(frozen=True)
class SNCurve:
    """A two-slope S-N curve ``log N = log a - m log(dsigma [MPa])``."""

    #: Curve name (``"F1"``) and environment (``"air"`` / ``"seawater_cp"``).
    name: str
    environment: str
    #: Slope and intercept (log10, dsigma in MPa) up to the knee.
    m1: float
    log_a1: float
    #: Slope and intercept beyond the knee.
    m2: float
    log_a2: float
    #: Cycles at the knee [-].
    knee_cycles: float
    #: Thickness exponent k [-].
    thickness_exponent: float

    @property
    def label(self) -> str:
        """``"F1 seawater_cp"``."""
        return f"{self.name} {self.environment}"

    @property
    def knee_stress(self) -> float:
        """Stress range at the knee from the first slope [Pa] (thickness t <= t_ref)."""
        return 1e6 * 10.0 ** ((self.log_a1 - math.log10(self.knee_cycles)) / self.m1)

    @property
    def knee_stress_second_slope(self) -> float:
        """Stress range at the knee from the second slope [Pa] (a consistency check)."""
        return 1e6 * 10.0 ** ((self.log_a2 - math.log10(self.knee_cycles)) / self.m2)

    def thickness_factor(self, thickness: float) -> float:
        """(t / t_ref)^k for t > t_ref, else 1 [-] (``thickness`` in m)."""
        if thickness <= REFERENCE_THICKNESS:
            return 1.0
        return (thickness / REFERENCE_THICKNESS) ** self.thickness_exponent

    def cycles(self, stress_range: NDArray | float, thickness: float = 0.0) -> NDArray:
        """Allowable cycles N [-] at stress ranges [Pa]; inf for a zero range."""
        s = np.abs(np.asarray(stress_range, float)) * self.thickness_factor(thickness) / 1e6
        out = np.full(s.shape, np.inf)
        pos = s > 0
        logs = np.log10(s[pos])
        knee = math.log10(self.knee_stress / 1e6)
        out[pos] = 10.0 ** np.where(logs >= knee, self.log_a1 - self.m1 * logs,
                                    self.log_a2 - self.m2 * logs)
        return out

    def damage(self, stress_range: NDArray, counts: NDArray | float = 1.0,
               thickness: float = 0.0) -> float:
        """Miner's sum sum(n_i / N_i) of cycles with ranges [Pa] and counts n_i [-]."""
        r = np.asarray(stress_range, float)
        if r.size == 0:
            return 0.0
        return float(np.sum(np.broadcast_to(np.asarray(counts, float), r.shape)
                            / self.cycles(r, thickness)))


def sn_curve(name: str, environment: str = "seawater_cp") -> SNCurve:
    """The DNV-RP-C203 curve ``name`` (``B1 C D E F F1 F3``) in ``environment``.

    Raises
    ------
    ValueError
        For a curve or environment not in the table.
    """
    if name not in _TABLE:
        raise ValueError(f"unknown S-N curve {name!r} (known: {', '.join(CURVE_NAMES)})")
    if environment not in KNEE_CYCLES:
        raise ValueError(f"unknown environment {environment!r} (known: "
                         f"{', '.join(ENVIRONMENTS)})")
    m1, a_air, a_sea, a2, k = _TABLE[name]
    log_a1 = a_air if environment == "air" else a_sea
    return SNCurve(name, environment, m1, log_a1, SECOND_SLOPE, a2, KNEE_CYCLES[environment], k)


def all_curves() -> list[SNCurve]:
    """Every curve of the table in both environments."""
    return [sn_curve(n, e) for n in CURVE_NAMES for e in ENVIRONMENTS]
