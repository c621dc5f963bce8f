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

#: table file -> column -> absolute tolerance (units of the column), for every row. Measured
#: maximum deviations in the comments: "FMA" is notebooks 05 and 06 re-executed with an empty
#: run cache, the model compiled with ``-mfma -ffp-contract=fast`` and one thread;
#: "ulp" is the same replays with 1-ulp perturbations of 10 % of the weather inputs.
TOLERANCES: dict[str, dict[str, float]] = {
    # per context; only the AGC3-exp1 rows move by more than the last printed digit.
    # FMA: delta_J 6.7e-3, CO2 3.3 ppm, RH 4.5e-3 pp, T 2e-4 °C; ulp: 1.45e-2, 7.2, 4.4e-3, 1.6e-4
    "tab_calibration_first_gates.csv": {"delta_J": 3e-2, "delta_CO2_rmse": 15.0,
                                        "delta_RH_rmse": 1e-2, "delta_T_rmse": 5e-4,
                                        "candidate_T_rmse": 5e-4},
    # means over the 38 contexts outside the searched AGC2 window. FMA: delta_J 4.8e-4, CO2
    # 0.24 ppm; ulp: delta_J 8.5e-4, CO2 0.43 ppm, RH 1.3e-4 pp, T 5.5e-6 °C
    "ext_calibration_subset.csv": {"delta_J": 2e-3, "delta_CO2_rmse": 1.0,
                                   "delta_RH_rmse": 5e-4, "delta_T_rmse": 5e-5},
    # the criteria of the 24-candidate search; the mean validation delta J moves (FMA: 4e-4),
    # the counts and the selection do not
    "ext_calibration_search_summary.csv": {"value": 2e-3},
    # W1 of the candidate's replays (FMA: 1e-4 on 2 of 560 rows, AGC3-exp1 MondayLettuce
    # temperature comfort: the last printed digit)
    "ext_comparability_rows.csv": {"w1_candidate": 5e-4},
}

#: Tighter tolerances for rows that are means over many contexts (the per-context deviations
#: have both signs and mostly cancel): table file -> (key column, key value) -> column -> tol.
#: FMA: the Mean row of the gates table moved delta_J 4.6e-4 and CO2 0.23 ppm.
ROW_TOLERANCES: dict[str, dict[tuple[str, str], dict[str, float]]] = {
    "tab_calibration_first_gates.csv": {("context", "Mean"): {
        "delta_J": 2e-3, "delta_CO2_rmse": 1.0, "delta_RH_rmse": 5e-4, "delta_T_rmse": 5e-5,
        "candidate_T_rmse": 5e-5}},
}


def tolerance(table: str, column: str, row: dict | None = None) -> float:
    """The absolute tolerance of ``column`` in the table file ``table`` (0: exact), in the row
    ``row`` (``{column: text}``) where :data:`ROW_TOLERANCES` names it."""
    for (key, value), columns in ROW_TOLERANCES.get(table, {}).items():
        if row is not None and row.get(key) == value and column in columns:
            return columns[column]
    return TOLERANCES.get(table, {}).get(column, 0.0)
