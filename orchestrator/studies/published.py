"""Every number the two papers publish that our studies compare against, in one place.

Each constant names its source in the paper (figure, table, section, equation); ``docs/papers.md``
restates the papers and lists the same numbers. Text values are quoted as the papers give them,
where they give a bound or a trend rather than a number.
"""

# -- Paper A: Inel, Medjbouri, Carbone, Actuators 2021, 10, 97 -------------------------------------

PAPER_A_WINDOWS = ((0.0, 0.3), (0.5, 0.8))   # s, the two windows of Figures 9-10's RMS errors

# least-squares average (RMS) tracking errors (cm), Figures 9-10: (axis, window) -> (NCGPC, CTC)
PAPER_A_RMS_CM = {
    ("x", "0-0.3"): (0.04, 0.2), ("x", "0.5-0.8"): (0.2, 0.8),
    ("y", "0-0.3"): (0.2, 0.8), ("y", "0.5-0.8"): (0.1, 0.4),
}

# phase 1, NCGPC alone (Figures 5-8)
PAPER_A_NCGPC_MAX_ERROR_CM = {"x": "< 0.6", "y": "< 0.9"}          # 0-0.3 s
PAPER_A_NCGPC_WORST_TIME_S = "0.015"                               # time of the largest x error
PAPER_A_TORQUE_RANGE_NM = ("0.01 (limit)", "10 (limit)")           # Table 3 torque bounds
PAPER_A_TENSIONS = "positive, slightly negative in the transient"  # Figure 8

# phase 2, error ranges over 0-0.8 s, x and y (cm), Figures 9-10: controller -> (lowest, highest)
PAPER_A_ERROR_RANGE_CM = {"NCGPC": ("+0.2", "+0.4"), "CTC": ("-1.3", "+0.8")}
PAPER_A_CTC_GAP = "(CTC worse by ~90 %)"

# phase 3, Table 4 plants (Figures 11-14): controller -> (deviation from nominal, y error at 0.25 s), cm
PAPER_A_TABLE4_CM = {"NCGPC": ("0.03-0.05", "0.13"), "CTC": ("0.03-1", "0.94")}
PAPER_A_TABLE4_NCGPC_BETTER_PERCENT = "about 90"
PAPER_A_ERROR_AT_4S_CM = "-0.23 / 1.16"                            # x error at t = 4 s, NCGPC / CTC


# -- Paper B: Juarez-Perez et al., Actuators 2022, 11, 367 ----------------------------------------

PAPER_B_TENSION_BOUNDS_N = (10.0, 100.0)                          # Section 2.3, Figures 3, 11-13

# Table 1: the simulation's gains from eq. 21-22 (crossover 40 rad/s, phase margin 60 deg, K_i = 0.55)
PAPER_B_KP = 0.6357       # N m/rad
PAPER_B_KD = 0.0121       # N m s/rad

# eq. 24 average error e_a (m-rad), Section 5, Cases I-VI: case -> (roman numeral, e_a)
PAPER_B_CASES_EA = {
    "case1": ("I", 1.45e-4), "case2": ("II", 4.02e-4), "case3": ("III", 2.17e-4),
    "case4": ("IV", 3.87e-4), "case5": ("V", 1.98e-4), "case6": ("VI", 4.81e-4),
}

# prototype, Section 6.2, Figures 15-16: T* (N) -> maximum tracking error (mm)
PAPER_B_PROTOTYPE_MAX_ERROR_MM = {50: 16.0, 85: 0.5}

PAPER_B_VIBRATION_TREND = ("rises with T*", "falls with T*")       # Figure 8: sway frequency, amplitude
