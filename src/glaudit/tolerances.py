"""How far a committed table may move when it is re-made on another machine: the one place
where such tolerances are declared (``glaudit reproduce --check`` applies and reports them).

Why any are needed. On the contexts that log a CO2 setpoint but no dosing (AGC1, AGC3), the
replay doses CO2 by a proxy valve set once per 5-minute step from the simulated CO2
(:func:`glaudit.replay._logged_controls`): a sampled proportional controller whose loop gain is
the CO2 a full valve adds in one step over the 100 ppm band. For default GreenLight the gain is
1.44; for calibration candidates with a larger CO2 capacity it exceeds 2 (candidate 19 of the
paper search: 5.3), where such a loop is unstable and chatters chaotically, so a difference in
the last bit of one libm call grows about 2.7-fold per step until the replayed CO2 differs by
tens of ppm. Thread counts, OpenBLAS kernels, joblib and compiler flags without contraction
change no bit (measured); what another machine changes is glibc's choice of libm variant by CPU
(FMA or not) and a compiler that contracts ``a*b + c``. So these columns of the tables that
replay calibration candidates on those contexts are reproducible only to a tolerance.

Each tolerance is about twice the largest deviation measured under such changes (the model
compiled with ``-mfma -ffp-contract=fast``, glibc's non-FMA libm, 1-ulp weather perturbations),
recorded beside it. Every column not listed must reproduce to the character.
"""
from __future__ import annotations

#: table file -> column -> absolute tolerance (units of the column). Measured maximum
#: deviations in the comments.
TOLERANCES: dict[str, dict[str, float]] = {
    # row means over the 38 non-AGC2 contexts: delta_J 8.5e-4, CO2 0.43 ppm, RH 1.3e-4 pp,
    # T 5.5e-6 °C
    "ext_calibration_subset.csv": {"delta_J": 2e-3, "delta_CO2_rmse": 1.0,
                                   "delta_RH_rmse": 5e-4, "delta_T_rmse": 5e-5},
    # per context (AGC3-exp1 rows): delta_J 1.45e-2, CO2 7.2 ppm, RH 4.4e-3 pp, T 1.6e-4 °C
    "tab_calibration_first_gates.csv": {"delta_J": 3e-2, "delta_CO2_rmse": 15.0,
                                        "delta_RH_rmse": 1e-2, "delta_T_rmse": 5e-4,
                                        "candidate_T_rmse": 5e-4},
}


def tolerance(table: str, column: str) -> float:
    """The absolute tolerance of ``column`` in the table file ``table`` (0: exact)."""
    return TOLERANCES.get(table, {}).get(column, 0.0)
