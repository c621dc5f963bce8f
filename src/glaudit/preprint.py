"""The preprint's reported numbers, for side-by-side display only (never used as results).

Source: ``../shared/paper/calibration_first_reward_audit.tex`` (tables and results text).
"""
TAB_500K = {  # native reward mean ± sd over 3 seeds, margin vs scalar
    "Scalar-reward tomato baseline": (168.82, 0.99, None, None, "PASS"),
    "Component-reward tomato": (169.54, 0.78, 0.72, 0.45, "PASS"),
    "Component-reward cucumber": (169.47, 0.42, 0.66, 0.72, "PASS"),
}
CO2_TIMING = {  # replay seed: contrast component, contrast scalar, margin, 100-200 bin margin
    42: {"contrast_component": 0.452, "contrast_scalar": 0.437, "contrast_margin": 0.015,
         "margin_100-200": 0.067},
    456: {"contrast_component": 0.464, "contrast_scalar": 0.378, "contrast_margin": 0.086,
          "margin_100-200": -0.014},
}
S1 = {  # configuration: native mean, sd, delta vs full, delta vs scalar
    "Scalar-reward tomato baseline": (161.178, 1.288, -0.902, 0.000),
    "Full component-reward tomato": (162.079, 2.411, 0.000, 0.902),
    "No gated CO2 term": (161.315, 1.887, -0.764, 0.138),
    "No actuation proxy": (160.965, 2.565, -1.114, -0.212),
    "No humidity term": (162.640, 2.070, 0.560, 1.462),
    "No screen term": (161.240, 2.484, -0.839, 0.063),
}
S2 = {"Temperature direction": 0.0056, "Temperature comfort": 0.0043, "Actuation proxy": 0.0039,
      "Screen": 0.0029, "CO2 direction": 0.0027, "Light": -0.0021, "Humidity/VPD": -0.0019}
S3 = {"Temperature comfort x Temperature direction": 0.0099,
      "Temperature direction x Actuation proxy": 0.0095,
      "Temperature direction x Screen": 0.0085,
      "Temperature direction x CO2 direction": 0.0083,
      "Temperature comfort x Actuation proxy": 0.0082}
S4 = {  # (configuration, weight): reward mean, sd, proxy mean, sd
    ("Scalar baseline", "fixed"): (0.5596, 0.0045, -0.6498, 0.0969),
    ("Component reward", 0.0): (0.5589, 0.0074, -0.4799, 0.1952),
    ("Component reward", 0.3): (0.5615, 0.0070, -0.5196, 0.0507),
    ("Component reward", 0.5): (0.5663, 0.0028, -0.4747, 0.0213),
    ("Component reward", 0.7): (0.5548, 0.0048, -0.4857, 0.1241),
    ("Component reward", 1.0): (0.5628, 0.0084, -0.6094, 0.0739),
    ("Component reward", 1.5): (0.5654, 0.0033, -0.5646, 0.1798),
}
S8 = {  # calibrated simulator, 500k: native mean, sd, delta vs rule floor, status
    "Scalar-reward tomato baseline": (89.526, 0.663, 22.690, "PASS"),
    "Component-reward tomato": (89.392, 0.540, 22.556, "PASS"),
}
S8_MARGINS = (0.554, -0.912, -0.042)  # matched-seed component - scalar, seeds 42, 123, 456
S9 = {  # 1M steps, seed: scalar, component, component - scalar, scalar / component vs floor
    "42": (88.096, 89.387, 1.291, 21.260, 22.551),
    "123": (89.383, 89.671, 0.288, 22.547, 22.835),
    "456": (88.420, 88.827, 0.406, 21.584, 21.991),
    "mean": (88.633, 89.295, 0.662, 21.797, 22.459),
}
CALIBRATION_SELECTED = {46: 14.982, 47: 72.632, 48: 3.000, 49: 5.211, 50: 4.675, 56: 1.101,
                        59: 0.110, 60: 2.37e-4, 61: 0.0185, 108: 4403.9, 109: 20.0, 172: 300.0}
CALIBRATION_GATES_MEAN = {"delta_J": 1.376, "delta_T_rmse": 0.184, "delta_RH_rmse": 4.274,
                          "delta_CO2_rmse": 562.529}
CALIBRATION_CONTEXTS = ("AICU", "Automatoes", "Digilog", "Reference")  # AGC2 teams selected
WASSERSTEIN = {"timestep": (0.01677, 0.01389), "daily_sum": (1.19748, 0.97708),
               "rows_improved": (62, 112)}
#: Real-log bridge (results text and Table S13): (dataset, score) -> rho, asymptotic p,
#: permutation p (None where the preprint gives none), n.
BRIDGE = {
    ("agc1", "composite"): (0.829, 0.042, 0.058, 6),
    ("agc2", "composite"): (0.200, None, None, 6),
    ("agc4", "composite"): (0.029, None, None, 6),
    ("agc2", "co2_direction"): (0.657, 0.156, 0.175, 6),
    ("agc2", "actuation_proxy"): (0.771, 0.072, 0.103, 6),
    ("agc4", "co2_direction"): (0.829, 0.042, 0.058, 6),
    ("pooled", "composite"): (0.467, 0.050, 0.053, 18),
}
BRIDGE_CI = {("agc1", "composite"): (0.000, 1.000), ("pooled", "composite"): (-0.016, 0.858)}
BRIDGE_DELTA_RHO_AGC1 = 0.172  # conditional prior minus "an earlier physics-prior variant"
BRIDGE_Q_STRONGEST = 0.101     # BH-FDR q of the strongest signals
#: tab:rule_fidelity / Table S5: actuator -> (component R2, scalar R2, component top feature,
#: scalar top feature), default simulator, depth-4 trees.
RULE_FIDELITY = {
    "uBoil": (0.762, 0.734, "RHair", "PAR total"),
    "uCO2": (0.764, 0.753, "VPD", "VPD"),
    "uThScr": (0.835, 0.652, "VPD", "hour sine"),
    "uVent": (0.688, 0.657, "outside RH", "VPD"),
    "uLamp": (0.838, 0.631, "wind speed", "wind speed"),
    "uBlScr": (0.750, 0.592, "radiation", "radiation"),
}
#: Table S10 (calibrated simulator): metric -> (scalar, component).
S10 = {"tree_r2": (0.945, 0.943), "forest_r2": (0.951, 0.956), "finite_rows": (2592, 2592),
       "failures": (0, 0)}
#: Table S11: (configuration, depth) -> (runs, mean actuator R2, mean actuator MAE).
S11 = {("component", 2): (3, 0.920, 0.0304), ("component", 3): (3, 0.934, 0.0240),
       ("component", 4): (3, 0.942, 0.0213), ("component", 5): (3, 0.949, 0.0191),
       ("scalar", 2): (3, 0.921, 0.0264), ("scalar", 3): (3, 0.933, 0.0200),
       ("scalar", 4): (3, 0.941, 0.0172), ("scalar", 5): (3, 0.946, 0.0151)}
#: Table S6: original (aggregation-contaminated) W1 per component.
S6_ORIGINAL_W1 = {"Temperature comfort": 5.043, "Temperature direction": 0.900,
                  "CO2 direction": 0.694, "Actuation proxy": 0.532, "Humidity/VPD": 0.466}
#: Results text: after scale matching the temperature-comfort W1 is 0.07-0.10 reward units.
S6_MATCHED_RANGE = (0.07, 0.10)
#: Table S7 counts: validation rows improved by the candidate and rows degrading > 1 °C.
S7_ROLLOUT_IMPROVED = (7, 7)
S7_GUARD_DEGRADED = (0, 7)
#: Replay-contract row counts (Methods): AGC2 5-min weather rows, hourly action/target rows of
#: the six AGC2 teams.
CONTRACT_ROWS = {"weather_rows": 47809, "hourly_rows_six_teams": 23910}

#: The preprint's caption of each of its figures (main text: its ``\caption``; supplementary
#: figures: the title of their subsection), LaTeX markup spelled out, by our artifact id: shown
#: on the figure's page beside ours.
FIGURE_CAPTIONS = {
    "fig:diagnostic_workflow": (
        "Calibration-first reward-audit workflow used in this study. A conditional component "
        "reward is retained both as a physics-prior training signal and as a record of component "
        "scores. Six checks are reported before reward claims are made: simulator learnability, "
        "time-conditioned behavior, real-log component scoring, component comparability, "
        "action-proxy tradeoffs, and rule fidelity."),
    "fig:co2_bins": (
        "Two-replay CO2 action diagnostic. The component reward increases day/night CO2 action "
        "contrast in both saved-policy replays (day n=1680, night n=1200 per replay), but "
        "radiation-bin margins are mixed across seeds. Points show component-minus-scalar "
        "normalized simulator actions, not CO2 mass-flow measurements."),
    "fig:calibration_curve": (
        "Calibration before/after comparison on the Automatoes AGC2 validation window. Default "
        "GreenLight (dashed red) diverges substantially from logged indoor climate (solid black), "
        "especially in relative humidity and CO2. The facility-adapted candidate (blue) improves "
        "the validation objective and substantially reduces relative-humidity and CO2 error, "
        "while temperature remains within the predefined no-worse-than-1 °C guard."),
    "fig:real_log_bridge": (
        "AGC logged-data bridge for the physics-prior reward. (A) The composite prior gives a "
        "positive but underpowered AGC1 cucumber rank correlation and a weak pooled signal across "
        "AGC1/2/4 after within-dataset standardization. (B) The conditional prior improves over "
        "an earlier physics-prior variant on AGC1 and AGC4 but not AGC2. (C) Component-level "
        "correlations are crop- and channel-specific, mapping where the prior aligns with "
        "production data and where crop-specific calibration is needed."),
    "fig:rule_fidelity_delta": (
        "Actuator-level change in shallow-tree rule fidelity under the physics-prior component "
        "reward relative to the scalar baseline. Positive values mean that the same action "
        "channel is more closely approximated by a depth-4 decision tree under the same rollout "
        "distribution. The largest gains occur for thermal-screen, lamp, and blackout-screen "
        "channels, indicating which actuator behaviors are most amenable to simulator-side rule "
        "inspection before facility-specific validation."),
    "figS1": "Supplementary Figure S1. 500k-step simulator learnability.",
    "figS2": "Supplementary Figure S2. Original component-gap artifact.",
    "figS3": "Supplementary Figure S3. AGC2 calibration deltas across unique contexts.",
}
