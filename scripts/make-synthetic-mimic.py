#!/usr/bin/env python3
"""Writes a synthetic stand-in for microsoft/mimic_sepsis's outputs: no MIMIC data, made up from a
seeded random generator, with the exact header and the same derivations as sepsis_cohort.py.

    scripts/make-synthetic-mimic.py [--trajectories 40] [--seed 0] [--out tests/data/mimic_sepsis]

writes OUT/sepsis_final_data_withTimes.csv (normalised) and
OUT/sepsis_final_data_RAW_withTimes.csv (raw values), as sepsis_cohort.py --process_raw does.

What is copied from the pipeline (so the reader's checks see what a real file holds):
* columns traj, step, m:presumed_onset, m:charttime, m:icustayid, the 47 o: features in file
  order, a:action, r:reward; traj counts from 1, step from 0; ints as ints, floats as Python repr
  (what pandas to_csv writes);
* actions: fluid bin 0 when input_4hourly == 0, else the quartile of its rank among the nonzero
  values (floor((rank/n + 0.2499999999)*4) + 1); the vasopressor bin likewise from
  max_dose_vaso (with 0.249999999999 and bin 0 of the nonzero ones raised to 1);
  action = (io - 1)*5 + (vc - 1);
* normalisation: binary columns - 0.5, then max_dose_vaso = log(x + 0.6); the 32 "norm" columns
  z-scored (population std), the 11 "log" ones zscore(log(0.1 + x)); column 46 of
  meta + features (input_total) doubled;
* reward 0, except 1 - 2*died on each trajectory's last row.
Everything else (the clinical values, their correlations, lengths, mortality) is invented.
Python 3 standard library only.
"""
import argparse
import math
import os
import random

META = ["presumed_onset", "charttime", "icustayid"]
BINARY = ["gender", "mechvent", "max_dose_vaso", "re_admission"]
NORM = ["age", "Weight_kg", "GCS", "HR", "SysBP", "MeanBP", "DiaBP", "RR", "Temp_C", "FiO2_1",
        "Potassium", "Sodium", "Chloride", "Glucose", "Magnesium", "Calcium", "Hb",
        "WBC_count", "Platelets_count", "PTT", "PT", "Arterial_pH", "paO2", "paCO2",
        "Arterial_BE", "HCO3", "Arterial_lactate", "SOFA", "SIRS", "Shock_Index",
        "PaO2_FiO2", "cumulated_balance"]
LOG = ["SpO2", "BUN", "Creatinine", "SGOT", "SGPT", "Total_bili", "INR",
       "input_total", "input_4hourly", "output_total", "output_4hourly"]
FEATURES = BINARY + NORM + LOG
COLUMNS = (["traj", "step"] + ["m:" + c for c in META] + ["o:" + c for c in FEATURES]
           + ["a:action", "r:reward"])

# Invented (mean, sd, decimals) per z-scored feature, and how strongly severity moves it.
NORM_SPEC = {
    "age": (65, 15, 1, 0), "Weight_kg": (80, 18, 1, 0), "GCS": (12, 3, 0, -0.5),
    "HR": (90, 17, 0, 0.4), "SysBP": (118, 20, 0, -0.5), "MeanBP": (78, 13, 0, -0.6),
    "DiaBP": (58, 11, 0, -0.4), "RR": (20, 5, 0, 0.3), "Temp_C": (37, 0.8, 1, 0.2),
    "FiO2_1": (0.45, 0.15, 2, 0.3), "Potassium": (4.1, 0.6, 1, 0), "Sodium": (139, 4, 0, 0),
    "Chloride": (105, 5, 0, 0), "Glucose": (140, 45, 0, 0.1), "Magnesium": (2.0, 0.3, 1, 0),
    "Calcium": (8.3, 0.7, 1, 0), "Hb": (10, 1.8, 1, -0.2), "WBC_count": (12, 6, 1, 0.3),
    "Platelets_count": (200, 90, 0, -0.3), "PTT": (35, 12, 1, 0.2), "PT": (15, 4, 1, 0.2),
    "Arterial_pH": (7.38, 0.07, 2, -0.3), "paO2": (120, 50, 0, 0), "paCO2": (40, 8, 0, 0),
    "Arterial_BE": (-1, 4, 1, -0.4), "HCO3": (23, 4, 0, -0.3),
    "Arterial_lactate": (2.2, 1.6, 1, 0.6), "SOFA": (6, 3, 0, 0.8), "SIRS": (2, 1, 0, 0.3),
    "Shock_Index": (0.8, 0.2, 2, 0.5), "PaO2_FiO2": (280, 100, 0, -0.3),
    "cumulated_balance": (3000, 3500, 0, 0.3),
}
# Invented (log-mean, log-sd, decimals, severity coupling) per log feature (fluids apart).
LOG_SPEC = {
    "SpO2": (4.58, 0.02, 0, -0.2), "BUN": (3.2, 0.6, 0, 0.3), "Creatinine": (0.3, 0.6, 1, 0.3),
    "SGOT": (3.9, 0.9, 0, 0.2), "SGPT": (3.6, 0.9, 0, 0.2), "Total_bili": (0.1, 0.8, 1, 0.2),
    "INR": (0.3, 0.25, 1, 0.2), "output_total": (7.5, 1.0, 0, -0.1),
    "output_4hourly": (5.3, 0.9, 0, -0.3),
}


def rankdata(values):
    """scipy.stats.rankdata (average ranks of ties), 1-based."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def bins(values, offset, raise_zero):
    """sepsis_cohort.py's 1-based bins: 1 for zero, quartiles of the nonzero values 2..5."""
    nonzero = [v for v in values if v != 0]
    ranks = rankdata(nonzero)
    quart = [math.floor((r / len(nonzero) + offset) * 4) for r in ranks]
    if raise_zero:
        quart = [1 if q == 0 else q for q in quart]
    out, it = [], iter(quart)
    for v in values:
        out.append(next(it) + 1 if v != 0 else 1)
    return out


def zscore(column):
    mean = sum(column) / len(column)
    std = math.sqrt(sum((x - mean) ** 2 for x in column) / len(column))
    return [(x - mean) / std for x in column]


def cohort(n_traj, rng):
    rows = []  # dicts of raw values plus traj/step/meta/died
    for k in range(n_traj):
        # Mostly 4..20 windows, a few very short stays, at least one of the maximum 20.
        length = 20 if k == 0 else rng.choice([1, 2] + list(range(4, 21)) * 2)
        severity = rng.gauss(0, 1)
        died = rng.random() < 1 / (1 + math.exp(-(severity - 0.8) * 1.5))
        onset = float(rng.randrange(4_100_000_000, 5_000_000_000))
        start = onset - 24 * 3600
        gender, readm = rng.choice([0.0, 1.0]), float(rng.random() < 0.1)
        base = {f: rng.gauss(0, 1) for f in list(NORM_SPEC) + list(LOG_SPEC)}
        input_total = max(0.0, round(rng.gauss(1500, 1200)))
        output_total = 0.0
        for step in range(length):
            severity += rng.gauss(0.05 if died else -0.05, 0.3)
            r = {"traj": k + 1, "step": step, "presumed_onset": onset,
                 "charttime": start + 4 * 3600 * step, "icustayid": float(200001 + k),
                 "died": died, "gender": gender, "re_admission": readm,
                 "mechvent": float(rng.random() < 1 / (1 + math.exp(-severity)))}
            for f, (mean, sd, dec, coupling) in NORM_SPEC.items():
                z = 0.7 * base[f] + 0.3 * rng.gauss(0, 1) + coupling * severity
                r[f] = round(mean + sd * z, dec)
            for f, (mu, sd, dec, coupling) in LOG_SPEC.items():
                z = 0.7 * base[f] + 0.3 * rng.gauss(0, 1) + coupling * severity
                r[f] = round(math.exp(mu + sd * z), dec)
            r["SpO2"] = min(r["SpO2"], 100.0)
            # Treatment: vasopressors more likely when sick and hypotensive, fluids most windows.
            p_vaso = 1 / (1 + math.exp(-(severity - 0.5 - (r["MeanBP"] - 78) / 15)))
            r["max_dose_vaso"] = (round(math.exp(rng.gauss(-1.6, 0.9)), 3)
                                  if rng.random() < p_vaso else 0.0)
            r["input_4hourly"] = (round(math.exp(rng.gauss(5.2, 1.0)))
                                  if rng.random() < 0.7 else 0.0)
            input_total += r["input_4hourly"]
            output_total += r["output_4hourly"]
            r["input_total"] = float(input_total)
            r["output_total"] = float(output_total)
            r["cumulated_balance"] = input_total - output_total
            rows.append(r)
    io = bins([r["input_4hourly"] for r in rows], 0.2499999999, False)
    vc = bins([r["max_dose_vaso"] for r in rows], 0.249999999999, True)
    for r, i, v in zip(rows, io, vc):
        r["action"] = (i - 1) * 5 + (v - 1)
    return rows


def table(rows, normalised):
    cols = {f: [r[f] for r in rows] for f in FEATURES}
    if normalised:
        for f in BINARY:
            cols[f] = [x - 0.5 for x in cols[f]]
        cols["max_dose_vaso"] = [math.log(x + 0.6) for x in cols["max_dose_vaso"]]
        for f in NORM:
            cols[f] = zscore(cols[f])
        for f in LOG:
            cols[f] = zscore([math.log(0.1 + x) for x in cols[f]])
        # MIMICzs[:, 46] = 2*MIMICzs[:, 46]: index 46 of meta + features.
        doubled = (META + FEATURES)[46]
        cols[doubled] = [2 * x for x in cols[doubled]]
    lines = [",".join(COLUMNS)]
    last = {}
    for i, r in enumerate(rows):
        last[r["traj"]] = i
    for i, r in enumerate(rows):
        reward = (1.0 - 2.0 * r["died"]) if last[r["traj"]] == i else 0.0
        fields = [str(r["traj"]), str(r["step"])] + [repr(float(r[m])) for m in META]
        fields += [repr(float(cols[f][i])) for f in FEATURES]
        fields += [str(r["action"]), repr(reward)]
        lines.append(",".join(fields))
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trajectories", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="tests/data/mimic_sepsis")
    args = ap.parse_args()
    rows = cohort(args.trajectories, random.Random(args.seed))
    os.makedirs(args.out, exist_ok=True)
    for name, normalised in (("sepsis_final_data_withTimes.csv", True),
                             ("sepsis_final_data_RAW_withTimes.csv", False)):
        with open(os.path.join(args.out, name), "w", newline="") as f:
            f.write(table(rows, normalised))
    died = len({r["traj"] for r in rows if r["died"]})
    print(f"{args.out}: {args.trajectories} trajectories, {len(rows)} rows, {died} died")


if __name__ == "__main__":
    main()
