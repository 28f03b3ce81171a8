#!/usr/bin/env python
"""Regenerate docs/results.md (and docs/figures/) from the run directories under
experiments/out/.

    python experiments/make_results.py [--out-root experiments/out] [--docs docs]

Every number of ours in the document is read here from a run's summary.json,
designs.csv, aggregate.md or .hydra/config.yaml; the paper's numbers are the constants
in ``PAPER`` below (Table 3, the Results and the Validation sections). Runs that are
missing are reported as missing, with the command that makes them.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN_3GT = ROOT / "runs" / "3gt_full"     # --run-3gt: the sharded full-resolution 3GT run
sys.path.insert(0, str(ROOT))

# ---------------------------------------------------------------- the paper's numbers
PAPER_PINION = 17
PAPER = {   # Table 3 (CADC): design teeth over N_t = 17 and E_ac(t_f) [kWh]
    "baseline": {"label": "FGT (baseline)", "gears": [31], "fd": 74, "energy": 8.48},
    "fgt_constr": {"label": "FGT (gradeab. constr.)", "gears": [55], "fd": 38, "energy": 8.30},
    "fgt_none": {"label": "FGT (no gradeab. constr.)", "gears": [46], "fd": 31, "energy": 8.12},
    "2gt": {"label": "2GT (optimized)", "gears": [48, 20], "fd": 44, "energy": 8.23},
}
PAPER_FEASIBLE = {"fgt": 355, "2gt": 65820}      # Results: feasible designs
PAPER_TIME_S = {"fgt": 40.0, "2gt": 7 * 3600.0}  # Results: computation time
PAPER_HARDWARE = "AMD Ryzen 5 5600x CPU and NVIDIA GeForce RTX 3070 Ti GPU"
PAPER_NEDC = {"battery_kwh": 1.37, "wh_per_km": 125.7, "oem_wh_per_km": 126.0}
PAPER_2GT_SAVING_PCT = 0.8        # 2GT vs the constrained FGT (Results)
PAPER_NONE_VS_CONSTR_PCT = 2.2    # unconstrained vs constrained FGT (Results)
PAPER_NONE_INCLINATION_DEG = 5.0  # what the unconstrained FGT optimum can climb (Results)
PAPER_BETA_MAX_DEG = 7.5          # Table 2
PAPER_BASELINE_TEXT = (1.88, 4.24)  # Validation: "gamma_1 ~ 1.88, gamma_fd ~ 4.24"
PAPER_SIGMA_S_MPA = 0.625         # Appendix table: the printed shaft stress sigma_s

# ---------------------------------------------------------------- our runs
TABLE3_RUNS = [  # (key of PAPER, run dir under table3/, our label, the script part)
    ("baseline", "fgt_baseline", "FGT baseline (`design=leaf_baseline`)", "baseline"),
    ("fgt_constr", "fgt_paper", "FGT, gradeability as printed (`constraints=paper`)", "fgt"),
    ("fgt_constr", "fgt_launch_peak_accel",
     "FGT, launch on the slope at a_max (`constraints=launch_peak_accel`)", "fgt"),
    ("fgt_none", "fgt_none", "FGT, no gradeability (`constraints=none`)", "fgt"),
    ("2gt", "2gt_paper", "2GT, full grid (`constraints=paper`)", "2gt"),
    ("2gt", "2gt_launch_peak_accel", "2GT, full grid (`constraints=launch_peak_accel`)",
     "2gt_launch"),
    ("2gt", "2gt_paper_step2", "2GT, every 2nd tooth (`teeth_step=2`, `constraints=paper`)",
     "2gt_coarse"),
]
# Table 3 as the paper set it up (+preset=paper: CADC with Motorway 150, launch rule with
# a_launch = 10 km/h/s, combined motor-map reading): bash experiments/paper_table3.sh preset preset_2gt
TABLE3_PRESET_RUNS = [
    ("baseline", "pp_fgt_baseline", "FGT baseline (`+preset=paper design=leaf_baseline`)", "preset"),
    ("fgt_constr", "pp_fgt", "FGT, launch rule (`+preset=paper`)", "preset"),
    ("fgt_none", "pp_fgt_none", "FGT, no gradeability (`+preset=paper constraints=none`)", "preset"),
    ("2gt", "pp_2gt", "2GT, full grid (`+preset=paper`)", "preset_2gt"),
]
PAPER_DESIGN_RUNS = [("fgt_constr", "paper_design_fgt_constr"),
                     ("fgt_none", "paper_design_fgt_none"), ("2gt", "paper_design_2gt")]

STUDIES = [  # (dir under out/, title, what it answers, command)
    ("studies/inclination_fgt", "Gradeability demand, FGT",
     "How much energy does each degree of required launch gradeability cost, and which "
     "design does each demand pick? (`constraints=launch_peak_accel`, so the demand binds)",
     "bash experiments/study_inclination.sh fgt"),
    ("studies/inclination_2gt", "Gradeability demand, 2GT",
     "The same for the two-gear transmission, on the full teeth grid.",
     "bash experiments/study_inclination.sh 2gt"),
    ("studies/cycles_fgt", "Drive cycle, FGT",
     "Does the optimal reducer depend on the mission? `cadc`, `wltc3b`, `nedc` and "
     "`cadc_motorway150` (the CADC with its faster motorway part); compare Wh/km across "
     "cycles, E_ac is per cycle.",
     "bash experiments/study_cycles.sh fgt"),
    ("studies/cycles_2gt", "Drive cycle, 2GT",
     "The same for the 2GT on the full teeth grid.",
     "bash experiments/study_cycles.sh 2gt"),
    ("studies/pinion_fgt", "Pinion teeth N_t, FGT",
     f"The paper fixes N_t = {PAPER_PINION} (ratio step 1/{PAPER_PINION}). What do a "
     "smaller and a larger pinion (`transmission.pinion_teeth`) change?",
     "bash experiments/study_pinion.sh fgt"),
    ("studies/pinion_2gt", "Pinion teeth N_t, 2GT",
     "The same for the 2GT on the full teeth grid.",
     "bash experiments/study_pinion.sh 2gt"),
    ("models/shaft_sizing", "Model choice: shaft sizing",
     "`tau_allow` (ours: shafts sized for the allowable torsional stress "
     "`gearbox.layout.tau_allow`) vs `paper` (the printed "
     f"sigma_s = {PAPER_SIGMA_S_MPA} MPa): gearbox mass, inertia and churning change with the shafts.",
     "bash experiments/model_choices.sh shaft_sizing"),
    ("models/shaft_sizing_baseline", "Model choice: shaft sizing, the baseline design",
     "With the printed sigma_s no design can follow the CADC, so the sweep above has no "
     "result for `paper`; here the baseline reducer (`design=leaf_baseline`) is evaluated under both "
     "sizings: its gearbox mass and energy.",
     "bash experiments/model_choices.sh shaft_sizing"),
    ("models/immersion", "Model choice: oil immersion",
     "Which gears dip into the oil (`final_drive` ours, `all_gears`, `none`): the churning "
     "share of the gearbox loss.",
     "bash experiments/model_choices.sh immersion"),
    ("models/scheme", "Model choice: cycle discretisation",
     "Euler forward (paper, a_k = v_{k+1} - v_k at v_k) vs midpoint (the default: speed and "
     "acceleration at the middle of the step; docs/models.md P8).",
     "bash experiments/model_choices.sh scheme"),
    ("models/map_scaling", "Model choice: motor map scaling",
     "The measured map's torque axis ends below Table 1's T_max: scale it to T_max "
     "(`linear`, ours) or use it as measured (`none`).",
     "bash experiments/model_choices.sh map_scaling"),
]

# figures shown in results.md: (source under out/, name in docs/figures/, caption)
FIGURES = [
    ("table3/fgt_launch_peak_accel/design_space.png", "fgt_design_space.png",
     "FGT design space on the CADC with the binding launch rule (`constraints=launch_peak_accel`):"
     " E_ac of every feasible design, the gradeability and top-speed bounds, the optimum."),
    ("table3/fgt_launch_peak_accel/efficiency_maps.png", "fgt_efficiency_maps.png",
     "Gearbox (left) and motor (right) efficiency maps of the constrained FGT optimum with "
     "its CADC operating points (paper Fig. 1)."),
    ("table3/2gt_paper/efficiency_maps.png", "2gt_efficiency_maps.png",
     "Gearbox efficiency per gear and motor map of the 2GT optimum (full grid) with the "
     "operating points per gear (paper Fig. 3)."),
    ("table3/2gt_paper/shift_trajectory.png", "2gt_shift_trajectory.png",
     "Optimal shift trajectory of the 2GT optimum (full grid) over the CADC (paper Fig. 3)."),
    ("table3/2gt_paper_step2/efficiency_maps.png", "2gt_step2_efficiency_maps.png",
     "Gearbox efficiency per gear and motor map of the 2GT optimum on every second tooth "
     "count, with the operating points per gear."),
    ("table3/2gt_paper_step2/shift_trajectory.png", "2gt_step2_shift_trajectory.png",
     "Optimal shift trajectory of the 2GT optimum (teeth_step=2) over the CADC."),
]


# ---------------------------------------------------------------- helpers
def load(run: Path) -> dict | None:
    """A run's summary.json; an evaluate's one design (its ``design`` block, which it does not
    call best) is also read as the row's ``best``, as a sweep's optimum is."""
    p = run / "summary.json"
    if not p.is_file():
        return None
    s = json.loads(p.read_text())
    if "best" not in s and isinstance(s.get("design"), dict):
        s["best"] = s["design"]
    return s


def run_config(run: Path) -> dict | None:
    p = run / ".hydra" / "config.yaml"
    if not p.is_file():
        return None
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.load(p), resolve=True)


def design_str(gears, fd, nt) -> str:
    return " ".join(f"{k}/{nt}" for k in gears) + f", fd {fd}/{nt}"


def ratio_str(gears, fd, nt) -> str:
    return " ".join(f"{k / nt:.3f}" for k in gears) + f"; {fd / nt:.3f}"


def pct(a, b) -> float | None:
    if a is None or b is None:
        return None
    return 100.0 * (a - b) / b


def f(x, nd=2, signed=False) -> str:
    if x is None:
        return "n/a"
    return f"{x:+.{nd}f}" if signed else f"{x:.{nd}f}"


def cycle_a_max(run: Path) -> float | None:
    """Peak acceleration [m/s^2] of the run's cycle (its name and scheme from the config)."""
    cfg = run_config(run)
    if cfg is None:
        return None
    from evtx_jax.powertrain.cycles import load_cycle

    c = cfg["cycle"]
    return float(load_cycle(str(c["name"]), scheme=str(c.get("scheme", "midpoint"))).a_max)


def inclination_deg(run: Path, gears, fd, nt, accel=0.0) -> float | None:
    """Steepest road [deg] the design launches on (standstill, no acceleration), with
    the run's vehicle and motor: evtx_jax.designspace.max_inclination_deg."""
    cfg = run_config(run)
    if cfg is None:
        return None
    from evtx_jax.codesign.designspace import max_inclination_deg

    v, m = cfg["vehicle"], cfg["motor"]
    g1 = gears[0] * fd / nt ** 2
    return float(max_inclination_deg(g1, float(m["max_torque_nm"]), float(v["wheel_radius_m"]),
                                     float(v["mass_kg"]), float(v["rolling_resistance"]),
                                     float(v.get("gravity_ms2", 9.81)), accel=accel))


def best_row_inclination(run: Path, best: dict) -> float | None:
    p = run / "designs.csv"
    if not p.is_file():
        return None
    gears, fd = best["teeth"]["gears"], best["teeth"]["final_drive"]
    with open(p, newline="") as fh:
        for r in csv.DictReader(fh):
            if int(r["k_fd"]) == fd and all(int(r[f"k_{j + 1}"]) == k for j, k in enumerate(gears)):
                return float(r["max_inclination_deg"])
    return None


def grade_threshold(run: Path) -> dict | None:
    """gamma_1 gamma_fd lower bound of the run's gradeability rule (None: none)."""
    cfg = run_config(run)
    if cfg is None:
        return None
    return cfg.get("constraints")


def shrink_png(src: Path, dst: Path, max_px: int = 1400) -> None:
    """Copy a figure, downscaled to max_px and palettised (keeps the repository small)."""
    try:
        from PIL import Image
    except ImportError:
        shutil.copyfile(src, dst)
        return
    with Image.open(src) as im:
        im = im.convert("RGB")
        im.thumbnail((max_px, max_px), Image.LANCZOS)
        im.quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                    dither=Image.Dither.NONE).save(dst, optimize=True)


# ---------------------------------------------------------------- sections
def section_table3(out: Path, lines: list[str], table=None, baseline="fgt_baseline",
                   heading="## Paper Table 3: transmission designs on the CADC",
                   intro: str = "") -> dict:
    """Table 3 rows of ``table`` (default: the older runs on our CADC, Motorway 130)."""
    table = TABLE3_RUNS if table is None else table
    T = out / "table3"
    runs = {name: load(T / name) for _, name, _, _ in table}
    base = runs.get(baseline)
    lines += [heading, "", *([intro, ""] if intro else []),
              "Our optimum beside the paper's, row by row (teeth over the pinion's "
              f"N_t = {PAPER_PINION}; E_ac = motor electrical input over the cycle, the paper's "
              "objective). \"vs baseline\" is each row's E_ac against its own baseline "
              "(ours against ours, the paper's against the paper's): the model offset cancels "
              "there, so it is the column to compare.", "",
              "| configuration | paper: design | paper E_ac [kWh] | paper vs baseline [%] "
              "| ours: design | ratios | E_ac [kWh] | vs paper [%] | vs baseline [%] "
              "| battery [Wh/km] | gearbox [kg] | feasible designs (paper) | max. incline [deg] |",
              "|---|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    pb = PAPER["baseline"]["energy"]
    missing = []
    for key, name, label, part in table:
        s = runs[name]
        p = PAPER[key]
        pd = design_str(p["gears"], p["fd"], PAPER_PINION)
        if s is None:
            missing.append((name, part))
            continue
        b = s["best"]
        nt = b["teeth"]["pinion"]
        g, fd = b["teeth"]["gears"], b["teeth"]["final_drive"]
        e = b["energy_kwh"]
        vs_base = pct(e, base["best"]["energy_kwh"]) if base else None
        if s.get("n_feasible") is not None:
            tr = s["transmission"]
            pf = PAPER_FEASIBLE.get(tr) if (key != "fgt_none" and "step" not in name) else None
            feas = f"{s['n_feasible']:,}" + (f" ({pf:,})" if pf else "")
        else:
            feas = "(one design)"
        incl = best_row_inclination(T / name, b)
        if incl is None:
            incl = inclination_deg(T / name, g, fd, nt)
        lines.append(
            f"| {label} | {pd} | {p['energy']:.2f} | "
            f"{f(pct(p['energy'], pb), 2, True) if key != 'baseline' else '0'} | "
            f"{design_str(g, fd, nt)} | {ratio_str(g, fd, nt)} | {e:.3f} | "
            f"{f(pct(e, p['energy']), 1, True)} | {f(vs_base, 2, True)} | "
            f"{f(b['battery_wh_per_km'], 1)} | {f(b['gearbox_mass_kg'], 1)} | {feas} | "
            f"{f(incl, 2)} |")
    lines.append("")
    if missing:
        lines.append("Not run yet: " + ", ".join(
            f"`{n}` (`bash experiments/paper_table3.sh {p}`)" for n, p in missing) + ".")
        lines.append("")
    return runs


def section_preset_targets(out: Path, runs: dict, lines: list[str]) -> None:
    """Issue 15's targets on the paper's problem, read from the ``+preset=paper`` runs."""
    T = out / "table3"
    base, fgt, two = runs.get("pp_fgt_baseline"), runs.get("pp_fgt"), runs.get("pp_2gt")
    pd2 = load(T / "pp_design_2gt")
    items = []
    if base:
        e = base["best"]["energy_kwh"]
        d = pct(e, PAPER["baseline"]["energy"])
        items.append(f"baseline E_ac {e:.4f} kWh, {f(d, 2, True)} % against 8.48 (target 3 %: "
                     f"{'met' if abs(d) <= 3 else 'missed'})")
    if fgt:
        n = fgt["n_feasible"]
        d = pct(n, PAPER_FEASIBLE["fgt"])
        items.append(f"FGT feasible {n:,} against {PAPER_FEASIBLE['fgt']:,} ({f(d, 2, True)} %, "
                     f"target 3 %: {'met' if abs(d) <= 3 else 'missed'})")
    if two:
        n = two["n_feasible"]
        d = pct(n, PAPER_FEASIBLE["2gt"])
        items.append(f"2GT feasible {n:,} (static rule: {two.get('n_static_feasible', 0):,}) "
                     f"against {PAPER_FEASIBLE['2gt']:,} ({f(d, 2, True)} %, target 1 %: "
                     f"{'met' if abs(d) <= 1 else 'missed'})")
    if two and pd2:
        e_p, e_o = pd2["best"]["energy_kwh"], two["best"]["energy_kwh"]
        d = pct(e_p, e_o)
        b = two["best"]["teeth"]
        items.append(f"the paper's 2GT design 48/17, 20/17, fd 44/17 costs {e_p:.4f} kWh in our "
                     f"model, {f(d, 2, True)} % against our 2GT optimum "
                     f"{design_str(b['gears'], b['final_drive'], b['pinion'])} ({e_o:.4f} kWh; "
                     f"target 0.3 %: {'met' if abs(d) <= 0.3 else 'missed'})")
    if not items:
        return
    lines += ["Against issue 15's targets: " + "; ".join(items) + ". A missed target is "
              "discussed with its cause in docs/models.md (section 13).", ""]


def section_counts_and_savings(out: Path, runs: dict, lines: list[str]) -> None:
    T = out / "table3"
    lines += ["### Feasible designs, savings, gradeability", ""]
    fp, fl, fn = runs.get("fgt_paper"), runs.get("fgt_launch_peak_accel"), runs.get("fgt_none")
    two = runs.get("2gt_paper") or runs.get("2gt_paper_step2")
    two_name = "2gt_paper" if runs.get("2gt_paper") else "2gt_paper_step2"
    rows = ["| quantity | paper | ours |", "|---|---:|---:|"]
    for lab, s in (("`constraints=paper`", fp), ("`constraints=launch_peak_accel`", fl),
                   ("`constraints=none`", fn)):
        if s:
            rows.append(f"| FGT candidates / pass top speed + gradeability / feasible on the "
                        f"CADC, {lab} | - / - / {PAPER_FEASIBLE['fgt'] if 'none' not in lab else '-'} | "
                        f"{s['n_candidates']:,} / {s['n_static_feasible']:,} / {s['n_feasible']:,} |")
    if two:
        rows.append(f"| 2GT candidates / pass top speed + gradeability / feasible on the CADC"
                    f"{' (teeth_step=2)' if two_name.endswith('step2') else ''} | - / - / "
                    f"{PAPER_FEASIBLE['2gt']:,} | {two['n_candidates']:,} / "
                    f"{two['n_static_feasible']:,} / {two['n_feasible']:,} |")
    pe = {k: v["energy"] for k, v in PAPER.items()}
    if fp and fn:
        rows.append(f"| unconstrained vs printed-rule FGT [%] | {-PAPER_NONE_VS_CONSTR_PCT:+.1f} "
                    f"(Table 3: {pct(pe['fgt_none'], pe['fgt_constr']):+.2f}) | "
                    f"{pct(fn['best']['energy_kwh'], fp['best']['energy_kwh']):+.2f} |")
    if fl and fn:
        rows.append(f"| unconstrained vs launch-rule FGT [%] | {-PAPER_NONE_VS_CONSTR_PCT:+.1f} | "
                    f"{pct(fn['best']['energy_kwh'], fl['best']['energy_kwh']):+.2f} |")
    two_l = runs.get("2gt_launch_peak_accel")
    for lab2, t2, labf, sf in (("2GT" + (" (teeth_step=2)" if two_name.endswith("step2") else "")
                                + ", printed rule", two, "printed-rule", fp),
                               ("2GT, launch rule", two_l, "launch-rule", fl)):
        if t2 and sf:
            rows.append(f"| {lab2} vs {labf} FGT [%] | {-PAPER_2GT_SAVING_PCT:+.1f} (Table 3: "
                        f"{pct(pe['2gt'], pe['fgt_constr']):+.2f}) | "
                        f"{pct(t2['best']['energy_kwh'], sf['best']['energy_kwh']):+.2f} |")
    if two_l:
        rows.append(f"| 2GT candidates / pass top speed + gradeability / feasible on the CADC, "
                    f"`constraints=launch_peak_accel` | - / - / {PAPER_FEASIBLE['2gt']:,} | "
                    f"{two_l['n_candidates']:,} / {two_l['n_static_feasible']:,} / "
                    f"{two_l['n_feasible']:,} |")
    for lab, s in (("FGT sweep (printed rule)", fp), ("2GT sweep" + (" (teeth_step=2)" if two_name.endswith("step2") else ""), two)):
        if s and s.get("timing_s"):
            t = s["timing_s"]
            pt = PAPER_TIME_S["fgt" if lab.startswith("FGT") else "2gt"]
            rows.append(f"| computation time, {lab} [s] | {pt:,.0f} ({PAPER_HARDWARE}) | "
                        f"{t['total']:,.0f} ({t.get('compile') or 0:.0f} compile, "
                        f"{t.get('evaluate') or 0:.0f} evaluate; {s['n_evaluated']:,} designs evaluated; "
                        f"{s['device']}, a machine shared with other jobs) |")
    lines += rows + [""]
    section_gradeability(out, runs, lines)


def section_gradeability(out: Path, runs: dict, lines: list[str]) -> None:
    """Steepest road of each design: standstill launch (the paper's printed rule solved
    for beta) and launch with the cycle's peak acceleration (the launch rule)."""
    T = out / "table3"
    ref = next((T / n for n in ("fgt_paper", "fgt_launch_peak_accel", "fgt_none", "fgt_baseline")
                if runs.get(n)), None)
    if ref is None:
        return
    amax = cycle_a_max(ref)
    lines += ["### Gradeability of each design", "",
              "The steepest road on which the car launches in first gear (motor at T_max, "
              "vehicle mass m_v, `evtx_jax.designspace.max_inclination_deg`): from standstill "
              "without accelerating (the printed rule solved for beta), and while accelerating "
              f"at the CADC's peak a_max = {amax:.3f} m/s^2 (the launch rule). The paper only "
              f"says that its unconstrained optimum climbs {PAPER_NONE_INCLINATION_DEG:.0f} deg "
              f"and that the constrained one meets beta_max = {PAPER_BETA_MAX_DEG} deg.", "",
              "| design | from | gamma_1 gamma_fd | standstill [deg] | at a_max [deg] | paper says |",
              "|---|---|---:|---:|---:|---|"]
    items = []
    for name, lab in (("fgt_baseline", "baseline (Table 3 teeth)"),
                      ("fgt_paper", "our optimum, printed rule"),
                      ("fgt_launch_peak_accel", "our optimum, launch rule"),
                      ("fgt_none", "our optimum, no gradeability"),
                      ("2gt_paper", "our 2GT optimum, printed rule (1st gear)"),
                      ("2gt_launch_peak_accel", "our 2GT optimum, launch rule (1st gear)"),
                      ("2gt_paper_step2", "our 2GT optimum, teeth_step=2 (1st gear)")):
        s = runs.get(name)
        if s:
            t = s["best"]["teeth"]
            items.append((lab, f"`{name}`", t["gears"], t["final_drive"], t["pinion"], ""))
    for key, claim in (("fgt_constr", f">= {PAPER_BETA_MAX_DEG} deg"),
                       ("fgt_none", f"{PAPER_NONE_INCLINATION_DEG:.0f} deg"),
                       ("2gt", f">= {PAPER_BETA_MAX_DEG} deg")):
        p = PAPER[key]
        items.append((f"paper's {p['label']}", "paper Table 3", p["gears"], p["fd"],
                      PAPER_PINION, claim))
    for lab, src, g, fd, nt, claim in items:
        lines.append(f"| {lab}: {design_str(g, fd, nt)} | {src} | {g[0] * fd / nt ** 2:.3f} | "
                     f"{f(inclination_deg(ref, g, fd, nt), 2)} | "
                     f"{f(inclination_deg(ref, g, fd, nt, accel=amax), 2)} | {claim} |")
    lines.append("")


def section_paper_designs(out: Path, runs: dict, lines: list[str]) -> None:
    T = out / "table3"
    got = [(k, n, load(T / n)) for k, n in PAPER_DESIGN_RUNS]
    if not any(s for _, _, s in got):
        lines += ["### The paper's optima in our model", "",
                  "Not run yet (`bash experiments/paper_table3.sh paper_designs`).", ""]
        return
    lines += ["### The paper's optima in our model", "",
              "Each of the paper's optimal designs evaluated with our model on the CADC, against "
              "our optimum of the same problem: how flat the optimum is, and whether the model "
              "or the design explains the gap.", "",
              "| paper's design | our E_ac of it [kWh] | our optima [kWh] | gap [%] "
              "| battery [Wh/km] | gearbox [kg] | shifts |", "|---|---:|---:|---:|---:|---:|---:|"]
    ours_for = {"fgt_constr": ["fgt_paper", "fgt_launch_peak_accel"], "fgt_none": ["fgt_none"],
                "2gt": ["2gt_paper", "2gt_launch_peak_accel", "2gt_paper_step2"]}
    for key, name, s in got:
        if s is None:
            continue
        p = PAPER[key]
        b = s["best"]
        opts = [(n, runs.get(n)) for n in ours_for[key] if runs.get(n)]
        refs, gaps = [], []
        for n0, o in opts:
            oe = o["best"]["energy_kwh"]
            refs.append(f"{oe:.3f} (`{n0}`)")
            gaps.append(f"{f(pct(b['energy_kwh'], oe), 2, True)} vs `{n0}`")
        ref = "; ".join(refs) or "n/a"
        gap = "; ".join(gaps) or "n/a"
        lines.append(f"| {p['label']} {design_str(p['gears'], p['fd'], PAPER_PINION)} | "
                     f"{f(b['energy_kwh'], 3) if s.get('feasible', True) else 'infeasible: cannot follow the CADC'} | "
                     f"{ref} | {gap} | {f(b['battery_wh_per_km'], 1)} | "
                     f"{f(b['gearbox_mass_kg'], 1)} | {b['n_shifts']} |")
    lines.append("")


def section_nedc(out: Path, lines: list[str]) -> None:
    s = load(out / "table3" / "fgt_baseline_nedc")
    lines += ["## Validation: the baseline on the NEDC", ""]
    if s is None:
        lines += ["Not run yet (`bash experiments/paper_table3.sh nedc`).", ""]
        return
    b = s["best"]
    w = b["battery_wh_per_km"]
    cfg = run_config(out / "table3" / "fgt_baseline_nedc") or {}
    mot = cfg.get("motor", {})
    eff = (f" (inverter {100 * mot['inverter_efficiency']:.1f} %, battery "
           f"{100 * mot['battery_efficiency']:.1f} %, `motor.inverter_model="
           f"{mot.get('inverter_model')}`)") if "inverter_efficiency" in mot else ""
    implied = PAPER_NEDC["battery_kwh"] * 1000 / b["distance_km"]
    lines += [
        f"The 2012 Leaf reducer ({design_str(b['teeth']['gears'], b['teeth']['final_drive'], b['teeth']['pinion'])}) on the NEDC, battery energy with the paper's "
        f"fixed inverter and battery efficiencies{eff}.", "",
        "| quantity | OEM | paper | ours |", "|---|---:|---:|---:|",
        f"| battery energy over the NEDC [kWh] | - | {PAPER_NEDC['battery_kwh']:.2f} | "
        f"{b['battery_energy_kwh']:.3f} |",
        f"| distance [km] | - | {PAPER_NEDC['battery_kwh'] / PAPER_NEDC['wh_per_km'] * 1000:.2f} "
        f"(1.37 kWh / 125.7 Wh/km) | {b['distance_km']:.3f} |",
        f"| battery energy per distance [Wh/km] | {PAPER_NEDC['oem_wh_per_km']:.0f} | "
        f"{PAPER_NEDC['wh_per_km']:.1f} | {w:.1f} |",
        f"| error against the OEM [%] | - | "
        f"{pct(PAPER_NEDC['wh_per_km'], PAPER_NEDC['oem_wh_per_km']):+.1f} | "
        f"{pct(w, PAPER_NEDC['oem_wh_per_km']):+.1f} |",
        f"| E_ac (motor input) over the NEDC [kWh] | - | - | {b['energy_kwh']:.3f} |",
        f"| gearbox mass [kg] | - | - | {b['gearbox_mass_kg']:.1f} |", "",
        f"The paper's two NEDC numbers do not agree with each other: "
        f"{PAPER_NEDC['battery_kwh']:.2f} kWh over the NEDC's {b['distance_km']:.2f} km "
        f"is {implied:.1f} Wh/km, not {PAPER_NEDC['wh_per_km']} (a paper inconsistency; "
        f"{PAPER_NEDC['wh_per_km']} Wh/km would need {PAPER_NEDC['wh_per_km'] * b['distance_km'] / 1000:.3f} kWh).",
        ""]
    aux = mot.get("auxiliary_power_w")
    rows = []
    for name, what, override in NEDC_CHOICES:
        r = load(out / "table3" / name)
        if r is None:
            rows.append(f"| {what} | `{override}` | not run (`bash experiments/paper_table3.sh "
                        "nedc`) | |")
            continue
        wa = r["best"]["battery_wh_per_km"]
        rows.append(f"| {what} | `{override}` | {wa:.1f} | {w - wa:+.1f} Wh/km "
                    f"({f(pct(w, wa), 1, True)} %) |")
    d = pct(w, PAPER_NEDC["oem_wh_per_km"])
    lines += [f"Every documented choice that moves this figure, switched back from the default "
              f"alone (the defaults include an auxiliary DC load of {aux} W):", "",
              "| choice | override | NEDC [Wh/km] with it | effect of the default |",
              "|---|---|---:|---:|"] + rows + ["",
              f"With the defaults the figure is {d:+.1f} % off the OEM's 126 Wh/km (target 1 %: "
              f"{'met' if abs(d) <= 1 else 'missed'}). The cause and what would settle it are in "
              "docs/models.md (13.2): the auxiliary load is the largest and least certain term "
              "(a generic value from the literature, not a Leaf measurement); a value fitted to "
              "hit 126 Wh/km is not used.", ""]


NEDC_CHOICES = [  # (run under table3/, the choice, its override): paper_table3.sh nedc
    ("nedc_aux0", "no auxiliary load", "motor.auxiliary_power_w=0"),
    ("nedc_noload_off", "no no-load losses (seals, splash drag, rolling floor)",
     "gearbox.bearing.splash_drag=false gearbox.bearing.seal_fraction=0 "
     "gearbox.mesh.rolling_torque_floor=0"),
    ("nedc_recovered", "all wheel inertia recovered when braking",
     "vehicle.wheel_inertia_braking=recovered"),
    ("nedc_combined", "motor map read as motor + inverter loss", "motor.map_reading=combined"),
    ("nedc_invmap", "the measured inverter map instead of a fixed 95 %", "motor.inverter_model=map"),
]


def s_duration(cfg: dict, b: dict) -> float:
    """Duration [s] of the run's cycle (from the packaged or given cycle file)."""
    from evtx_jax.powertrain.cycles import load_cycle

    name = (cfg.get("cycle") or {}).get("name", "nedc")
    return load_cycle(str(name)).duration_s


def section_studies(out: Path, figdir: Path, lines: list[str]) -> list[str]:
    from evtx_jax.report.aggregate import AggregateError, aggregate, collect

    lines += ["## Studies", "",
              "Each study is one Hydra multirun (`-m`) followed by `python -m evtx_jax.aggregate "
              "<dir>`; the tables below are the `aggregate.md` files, embedded as written "
              "(\"dE vs job 0\" is the energy change against the study's first job, "
              "\"max. incline\" the steepest road the best design launches on).", ""]
    notrun = []
    for sub, title, what, cmd in STUDIES:
        d = out / sub
        md = d / "aggregate.md"
        if not md.is_file():
            try:
                aggregate(d)
            except AggregateError:
                notrun.append((title, cmd))
                continue
        name = sub.replace("/", "_")
        lines += [f"### {title}", "", what, "", f"Command: `{cmd}` (outputs `experiments/out/{sub}/`)", "",
                  md.read_text().rstrip(), "", reading(d), ""]
        png = d / "aggregate.png"
        n_ok = sum(r["status"] == "ok" for r in collect(d))
        if png.is_file() and sub.startswith("studies/") and n_ok > 1:   # a few figures only
            shrink_png(png, figdir / f"{name}.png")
            lines += [f"![{title}: E_ac and battery Wh/km of the best design per job]"
                      f"(figures/{name}.png)", ""]
    if notrun:
        lines += ["Not run yet: " + "; ".join(f"{t} (`{c}`)" for t, c in notrun) + ".", ""]
    return [t for t, _ in notrun]


def reading(d: Path) -> str:
    """One generated sentence per study: the spread of the optimum over the jobs."""
    from evtx_jax.report.aggregate import collect

    rows = collect(d)
    ok = [r for r in rows if r["status"] == "ok" and r["energy_kwh"] is not None]
    bad = [r["job"] for r in rows if r not in ok]
    if not ok:
        return "*Reading:* no job has a result."
    if len(ok) == 1:
        return (f"*Reading:* only job {ok[0]['job']} has a result"
                + (f"; no result for job(s) {', '.join(bad)}." if bad else "."))
    per_km = len({r["cycle"] for r in ok}) > 1
    key, unit, nd = (("battery_wh_per_km", "Wh/km (battery; the cycles differ in length)", 1)
                     if per_km else ("energy_kwh", "kWh (E_ac)", 4))
    vals = [r[key] for r in ok]
    lo, hi = min(vals), max(vals)
    designs = {(r["pinion_teeth"], r["gear_teeth"], r["final_drive_teeth"]) for r in ok}
    txt = (f"*Reading:* over the {len(ok)} jobs with a result the optimum spans "
           f"{lo:.{nd}f} to {hi:.{nd}f} {unit}, a spread of {100 * (hi - lo) / lo:.2f} % of the "
           f"lowest; ")
    txt += ("the optimal design is the same in every job." if len(designs) == 1 else
            f"{len(designs)} different optimal designs.")
    if bad:
        txt += f" No result for job(s) {', '.join(bad)}."
    return txt


def section_figures(out: Path, figdir: Path, lines: list[str]) -> None:
    lines += ["## Figures", ""]
    shown = 0
    have_full_2gt = (out / "table3" / "2gt_paper" / "summary.json").is_file()
    for src, dst, cap in FIGURES:
        if have_full_2gt and "2gt_paper_step2" in src:
            continue
        p = out / src
        if not p.is_file():
            continue
        shrink_png(p, figdir / dst)
        lines += [f"![{cap}](figures/{dst})", "", f"*{cap}*", ""]
        shown += 1
    if not shown:
        lines += ["No figures yet (run `bash experiments/paper_table3.sh`).", ""]


# ---------------------------------------------------------------- missions (issue #14)
MISSIONS = [  # (mission, label)
    ("epa_combined", "EPA-style combined: UDDS 55 % / HWFET 45 % of the distance"),
    ("wltp", "WLTP-like: WLTC class 3b"),
    ("paper", "the paper's: the CADC"),
]
MISSIONS_BEGIN = "<!-- missions: generated by experiments/make_results.py --section missions -->"
MISSIONS_END = "<!-- /missions -->"


def section_missions(out: Path, figdir: Path, lines: list[str]) -> None:
    """Missions: best design by the weighted energy per km, range, the Pareto knees, the
    regret table and the Pareto figure of every packaged mission, FGT and 2GT (read from
    experiments/out/missions/<mission>_<transmission>/, made by experiments/missions.sh)."""
    lines += [MISSIONS_BEGIN, "## Missions: several cycles, one design", "",
              "`python -m evtx_jax.sweep +vehicle=leaf transmission=<fgt|2gt> mission=<name>` "
              "evaluates every design on every cycle of the mission (each cycle with its own "
              "optimal shift sequence) and ranks them by the distance-weighted E_ac per km "
              "(e = sum_i s_i E_i / d_i, s_i the distance shares); the range is the usable "
              "battery energy of `conf/vehicle/leaf.yaml` over the battery Wh/km. One design "
              "space per mission: top speed and gradeability use the mission's highest top "
              "speed and peak acceleration, and a design must follow every cycle. The regret "
              "table evaluates each cycle's own optimum (over the mission's designs) on every "
              "other cycle. Command: `bash experiments/missions.sh` (outputs "
              "`experiments/out/missions/`).", ""]
    missing = []
    for tr in ("fgt", "2gt"):
        for m, label in MISSIONS:
            run = out / "missions" / f"{m}_{tr}"
            s = load(run)
            if s is None or not s.get("mission"):
                missing.append(f"{m}_{tr}")
                continue
            b, mi = s["best"], s["mission"]
            nt = b["teeth"]["pinion"]
            cyc = ", ".join(f"{c['name']} ({100 * c['distance_share']:.0f} % of "
                            f"{mi['distance_km']:.1f} km)" for c in mi["cycles"])
            step = int(((run_config(run) or {}).get("transmission") or {}).get("teeth_step", 1))
            grid = ("" if step == 1 else f" (every {step}nd tooth count, `transmission.teeth_step="
                    f"{step}`: a coarser grid; `bash experiments/missions.sh 2gt` runs the full one)")
            lines += [f"### {tr.upper()}, {label}{grid}", "",
                      f"Cycles: {cyc}; {s['n_feasible']} designs feasible on every cycle "
                      f"(of {s['n_candidates']} candidates; mission top speed "
                      f"{mi['v_max_kmh']:.1f} km/h).", "",
                      f"* best design: {design_str(b['teeth']['gears'], b['teeth']['final_drive'], nt)} "
                      f"(ratios {ratio_str(b['teeth']['gears'], b['teeth']['final_drive'], nt)}): "
                      f"E_ac {f(b['energy_wh_per_km'], 1)} Wh/km, battery "
                      f"{f(b['battery_wh_per_km'], 1)} Wh/km, range {f(b.get('range_km'), 0)} km "
                      f"on {mi['usable_battery_kwh']} kWh, gearbox {f(b['gearbox_mass_kg'], 1)} kg, "
                      f"{b['n_shifts']} shifts over the cycles"]
            for axis, p in s.get("pareto", {}).items():
                k = p["knee"]
                lines.append(f"* Pareto front of E_ac per km vs `{axis}` ({p['sense']}imise): "
                             f"{p['n_front']} designs; knee {k['design']} at "
                             f"{f(k['energy_wh_per_km'], 1)} Wh/km and {axis} {f(k[axis], 2)}")
            lines += ["", "Regret: E_ac on each cycle of the design chosen for one cycle "
                      "(in brackets the extra energy against that cycle's own optimum).", "",
                      (run / "regret.md").read_text().rstrip(), ""]
            png = run / "pareto.png"
            if png.is_file():
                dst = f"mission_{m}_{tr}_pareto.png"
                shrink_png(png, figdir / dst)
                lines += [f"![Mission {m}, {tr.upper()}: E_ac per km vs gearbox mass and vs "
                          f"the steepest launch grade, Pareto fronts and knees](figures/{dst})", ""]
    if missing:
        lines += ["Not run yet: " + ", ".join(f"`missions/{x}`" for x in missing)
                  + " (`bash experiments/missions.sh`).", ""]
    lines += [MISSIONS_END, ""]


def _replace_section(docs: Path, out: Path, section, begin: str, end: str,
                     figure_glob: str) -> Path:
    """Regenerate one marked section of an existing docs/results.md (appended when absent):
    its figures (``figure_glob`` in docs/figures) are deleted and drawn again, the text between
    ``begin`` and ``end`` replaced; the rest of the file is left as it is."""
    figdir = docs / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    for old in figdir.glob(figure_glob):
        old.unlink()
    lines: list[str] = []
    section(out, figdir, lines)
    new = "\n".join(lines).rstrip() + "\n"
    path = docs / "results.md"
    text = path.read_text() if path.is_file() else ""
    if begin in text and end in text:
        a = text.index(begin)
        z = text.index(end) + len(end)
        text = text[:a] + new.rstrip() + text[z:]
    else:
        text = text.rstrip() + "\n\n" + new
    path.write_text(text.rstrip() + "\n")
    return path


def replace_missions_section(docs: Path, out: Path) -> Path:
    """Regenerate only the missions section of docs/results.md."""
    return _replace_section(docs, out, section_missions, MISSIONS_BEGIN, MISSIONS_END,
                            "mission_*.png")


# ---------------------------------------------------------------- issue 26: whole powertrain
SIZING_BEGIN = "<!-- sizing: generated by experiments/make_results.py --section sizing -->"
SIZING_END = "<!-- /sizing -->"
SIZING_STAGES = (("transmission", "transmission only"), ("motor", "+ motor"),
                 ("powertrain", "whole powertrain"))


def energy_causes(run: Path, s: dict) -> dict | None:
    """Where the optimum's battery energy goes, and the motor's operating points, from a run's
    summary (``best.loss_energy_kwh``, written with the explorer) and its designs_detail.npz
    (the optimum's time series, row 0): the loss energies [kWh] grouped as gearbox / motor /
    inverter / battery, the rest (battery energy minus the losses: the mechanical energy
    the drive delivers to the wheels net of what it recovers, by difference), the motor's
    energy-weighted efficiency in traction (sum omega T / sum P_ac over the steps with
    omega T > 0) and in regeneration (sum -P_ac / sum -omega T over omega T < 0), and the
    energy-weighted mean traction operating point (speed [rpm], torque [N m]). ``None``
    where the run has no loss split (a run written before the explorer)."""
    import numpy as np

    from evtx_jax.units import RADS_TO_RPM

    b = s.get("best", {})
    loss = b.get("loss_energy_kwh")
    det = run / "designs_detail.npz"
    if not loss or not det.is_file():
        return None
    d = np.load(det)
    w, t, pac = (np.asarray(d[f"series_{k}"][0], np.float64) for k in ("omega_m", "torque_m",
                                                                       "p_ac"))
    pm = w * t
    tr, rg = (pm > 0) & (pac > 0), pm < 0
    loss_kwh = {k: float(v) for k, v in loss.items()}
    groups = {"motor": loss_kwh.get("motor", 0.0), "inverter": loss_kwh.get("inverter", 0.0),
              "battery": loss_kwh.get("battery", 0.0)}
    groups["gearbox"] = sum(v for k, v in loss_kwh.items()
                            if k not in ("motor", "inverter", "battery"))
    e_batt = b.get("battery_energy_kwh")
    rest = None if e_batt is None else e_batt - sum(groups.values())
    wts = np.where(tr, pm, 0.0)
    return {"losses_kwh": groups, "rest_kwh": rest, "battery_kwh": e_batt,
            "eta_traction": float(pm[tr].sum() / pac[tr].sum()) if tr.any() else None,
            "eta_regen": float(-pac[rg].sum() / -pm[rg].sum()) if rg.any() else None,
            "mean_rpm": float((wts * w).sum() / wts.sum() * RADS_TO_RPM) if tr.any() else None,
            "mean_nm": float((wts * t).sum() / wts.sum()) if tr.any() else None}


def section_sizing(out: Path, figdir: Path, lines: list[str]) -> None:
    """Transmission only / + motor / whole powertrain, FGT against 2GT (3GT), per car, from
    the sized sweeps of experiments/sizing_study.sh (summary.json best.sizing)."""
    root = out / "sizing"
    lines += [SIZING_BEGIN, "## Whole powertrain: the motor and the battery sized with the ratios", "",
              "Every run is a sized sweep (`sizing=motor|powertrain`, docs/models.md 1.5d) on "
              "the CADC, so the three stages are massed, ranged and costed alike: *transmission "
              "only* is the car's motor and battery (`sizing=motor sizing.motor_scales=[1.0]`), "
              "*+ motor* the motor scales 0.6..1.4 with the car's battery, *whole powertrain* "
              "the motor scales x usable capacities. Mass closure: glider + motor (torque / "
              "4.83 N m/kg, 2012 Leaf EM57, ORNL) + battery (14.0 kg per usable kWh, 2011-12 "
              "Leaf pack) + gearbox (layout). The objective is the battery energy per km among "
              "the designs meeting the range target and the requirements (the targets per car "
              "in experiments/sizing_study.sh); cost: motor 3.3 USD/kW (U.S. DRIVE 2017), pack "
              "139 USD/kWh (BloombergNEF 2023), electricity 0.16 USD/kWh over 200,000 km (EIA "
              "2023; lifetime, gearbox and fixed motor costs assumed, conf/objective/cost.yaml). "
              "The 2GT and 3GT grids are swept every 3 teeth (the FGT every tooth). Run: "
              "`bash experiments/sizing_study.sh` (~15 min on the 2-core VM).", ""]
    cars = sorted(p.name for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    if not cars:
        lines += ["missing: `bash experiments/sizing_study.sh`", SIZING_END, ""]
        return
    for car in cars:
        runs = {}
        for d in sorted((root / car).iterdir()):
            s = load(d)
            if s is not None and "sizing" in s.get("best", {}):
                runs[d.name] = s
        if not runs:
            continue
        whole = next((r for n, r in runs.items() if n.endswith("_powertrain")),
                     next(iter(runs.values())))
        tg = whole["sizing"]
        num = lambda x: "off" if x is None else f"{x:g}"  # noqa: E731
        lines += [f"### {car}: 0-100 km/h <= {num(tg['max_accel_0_100_s'])} s, top speed >= "
                  f"{num(tg['min_top_speed_kmh'])} km/h in every stage; range >= "
                  f"{num(tg['range_km'])} km on the cycle for the whole powertrain (the other "
                  "stages keep the car's battery and report the range it gives)", "",
                  "| transmission | stage | design (teeth) | motor | battery [kWh] | mass [kg] "
                  "| energy [Wh/km] | range [km] | cost [USD] | 0-100 km/h [s] |",
                  "|---|---|---|---|---:|---:|---:|---:|---:|---:|"]
        for tx in ("fgt", "2gt", "3gt"):
            for stage, label in SIZING_STAGES:
                s = runs.get(f"{tx}_{stage}")
                if s is None:
                    continue
                b = s["best"]
                z = b["sizing"]
                t = b["teeth"]
                lines.append(
                    f"| {tx.upper()} | {label} | {design_str(t['gears'], t['final_drive'], t['pinion'])} "
                    f"| x{z['motor_scale']:.2f} ({z['motor_torque_nm']:.0f} N m, "
                    f"{z['motor_power_kw']:.0f} kW) | {z['battery_kwh']:.1f} "
                    f"| {z['masses_kg']['total']:.1f} | {z['energy_wh_per_km']:.2f} "
                    f"| {z['range_km']:.1f} | {z['cost_usd']['total']:.0f} "
                    f"| {z['accel_0_100_s']:.2f} |")
        lines.append("")
        for tx in ("fgt", "2gt"):
            o, g = load(root / car / f"{tx}_optimizer"), runs.get(f"{tx}_powertrain")
            if o is None or g is None or "sizing" not in (o.get("integer") or {}):
                continue
            oz, gz, t = o["integer"]["sizing"], g["best"]["sizing"], o["integer"]["teeth"]
            lines.append(
                f"Optimizer, {tx.upper()} whole powertrain (`python -m evtx_jax.optimize "
                f"+vehicle={car} transmission={tx} sizing=powertrain`, the same targets and "
                f"boxes, motor scale and capacity continuous): "
                f"{design_str(t['gears'], t['final_drive'], t['pinion'])}, x{oz['motor_scale']:.3f}, "
                f"{oz['battery_kwh']:.2f} kWh, {oz['energy_wh_per_km']:.3f} Wh/km"
                f"{'' if oz.get('meets_all') else ' (misses a target)'} against the grid's "
                f"{gz['energy_wh_per_km']:.3f} Wh/km: "
                f"{f(pct(oz['energy_wh_per_km'], gz['energy_wh_per_km']), 3, True)} % "
                f"(below the grid where the continuous sizes or the full teeth grid fall between "
                f"its points); wall time {o['timing_s']['total']:.0f} s against the grid "
                f"sweep's {g['timing_s']['total']:.0f} s.")
            lines.append("")
        for tx in ("fgt", "2gt", "3gt"):
            a, w = runs.get(f"fgt_powertrain"), runs.get(f"{tx}_powertrain")
            if tx == "fgt" or a is None or w is None:
                continue
            ea, ew = a["best"]["sizing"], w["best"]["sizing"]
            lines.append(
                f"{tx.upper()} against FGT, whole powertrain: energy "
                f"{f(pct(ew['energy_wh_per_km'], ea['energy_wh_per_km']), 2, True)} %, cost "
                f"{ew['cost_usd']['total'] - ea['cost_usd']['total']:+.0f} USD, mass "
                f"{ew['masses_kg']['total'] - ea['masses_kg']['total']:+.1f} kg (gearbox "
                f"{ew['masses_kg']['gearbox'] - ea['masses_kg']['gearbox']:+.1f} kg, motor "
                f"{ew['masses_kg']['motor'] - ea['masses_kg']['motor']:+.1f} kg, battery "
                f"{ew['masses_kg']['battery'] - ea['masses_kg']['battery']:+.1f} kg).")
            lines.append("")
        causes = {tx: energy_causes(root / car / f"{tx}_powertrain", runs[f"{tx}_powertrain"])
                  for tx in ("fgt", "2gt", "3gt") if f"{tx}_powertrain" in runs}
        causes = {k: v for k, v in causes.items() if v is not None}
        if causes:
            lines += [f"Where the battery energy of each whole-powertrain optimum goes ({car}, "
                      "one CADC; the optimum's own time series and loss split, "
                      "designs_detail.npz): losses per group, the rest (battery energy minus "
                      "the losses: what the drive delivers to the wheels net of what it "
                      "recovers), the motor's energy-weighted efficiency (traction: "
                      "sum omega T / sum P_ac; regeneration: the inverse) and its mean traction "
                      "operating point (weighted by the mechanical energy).", "",
                      "| transmission | battery [kWh] | wheels, net (rest) [kWh] | gearbox loss "
                      "[kWh] | motor loss [kWh] | inverter loss [kWh] | battery loss [kWh] | "
                      "motor eff. traction / regen [%] | mean traction point [rpm, N m] |",
                      "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
            for tx, c in causes.items():
                L = c["losses_kwh"]
                eta = lambda x: "n/a" if x is None else f"{100 * x:.1f}"  # noqa: E731
                lines.append(
                    f"| {tx.upper()} | {f(c['battery_kwh'], 3)} | {f(c['rest_kwh'], 3)} "
                    f"| {L['gearbox']:.3f} | {L['motor']:.3f} | {L['inverter']:.3f} "
                    f"| {L['battery']:.3f} | {eta(c['eta_traction'])} / {eta(c['eta_regen'])} "
                    f"| {f(c['mean_rpm'], 0)}, {f(c['mean_nm'], 0)} |")
            lines.append("")
            base = causes.get("fgt")
            for tx, c in causes.items():
                if tx == "fgt" or base is None or c["rest_kwh"] is None \
                        or base["rest_kwh"] is None:
                    continue
                dl = {k: 1e3 * (c["losses_kwh"][k] - base["losses_kwh"][k])
                      for k in ("gearbox", "motor", "inverter", "battery")}
                total = 1e3 * (c["battery_kwh"] - base["battery_kwh"])
                dr = 1e3 * (c["rest_kwh"] - base["rest_kwh"])
                big = max(dl, key=lambda k: abs(dl[k]))
                lines.append(
                    f"{tx.upper()} against FGT, whole powertrain, per CADC: battery energy "
                    f"{total:+.1f} Wh = wheels, net {dr:+.1f} Wh (mass and recovery) + gearbox "
                    f"{dl['gearbox']:+.1f} + motor {dl['motor']:+.1f} + inverter "
                    f"{dl['inverter']:+.1f} + battery {dl['battery']:+.1f} Wh; the largest "
                    f"loss change is the {big}'s. The motor's traction efficiency "
                    f"{100 * (base['eta_traction'] or 0):.1f} -> {100 * (c['eta_traction'] or 0):.1f} %"
                    f" at a mean traction point of {f(base['mean_rpm'], 0)} -> "
                    f"{f(c['mean_rpm'], 0)} rpm and {f(base['mean_nm'], 0)} -> "
                    f"{f(c['mean_nm'], 0)} N m.")
                lines.append("")
        for tx in ("fgt", "2gt", "3gt"):
            s = runs.get(f"{tx}_powertrain")
            fig = (root / car / f"{tx}_powertrain" / "sizing_pareto.png")
            if s is not None and fig.is_file():
                name = f"sizing_pareto_{car}_{tx}.png"
                shrink_png(fig, figdir / name)
                pk = s["sizing"].get("pareto", {})
                knees = "; ".join(
                    f"{k.replace('_', '-')}: knee x{v['knee']['motor_scale']:.2f}, "
                    f"{v['knee']['battery_kwh']:.1f} kWh, {v['knee']['battery_wh_per_km']:.1f} Wh/km, "
                    f"{v['knee']['cost_usd']:.0f} USD, {v['knee']['accel_0_100_s']:.2f} s"
                    for k, v in pk.items() if isinstance(v, dict) and v.get("knee"))
                lines += [f"![{car} {tx.upper()} whole powertrain: Pareto fronts cost-energy and "
                          f"energy-acceleration with their knees](figures/{name})", "",
                          f"{car} {tx.upper()} fronts ({knees}).", ""]
    lines += [SIZING_END, ""]


def replace_sizing_section(docs: Path, out: Path) -> Path:
    """Regenerate only the sizing section of docs/results.md."""
    return _replace_section(docs, out, section_sizing, SIZING_BEGIN, SIZING_END, "sizing_*.png")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-root", default=str(ROOT / "experiments" / "out"))
    ap.add_argument("--docs", default=str(ROOT / "docs"))
    ap.add_argument("--run-3gt", default=str(ROOT / "runs" / "3gt_full"),
                    help="the sharded full-resolution 3GT run (benchmarks/run_3gt_full_shards.sh)")
    ap.add_argument("--only", choices=["nspeed"], default=None,
                    help="rewrite only this section of the existing results.md")
    ap.add_argument("--section", choices=["missions", "sizing"], default=None,
                    help="regenerate only this section of the existing docs/results.md")
    a = ap.parse_args(argv)
    out, docs = Path(a.out_root), Path(a.docs)
    global RUN_3GT
    RUN_3GT = Path(a.run_3gt)
    if a.only == "nspeed":
        update_section(docs, out)
        return 0
    if a.section == "missions":
        print(f"wrote the missions section of {replace_missions_section(docs, out)}")
        return 0
    if a.section == "sizing":
        print(f"wrote the sizing section of {replace_sizing_section(docs, out)}")
        return 0
    figdir = docs / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    for old in figdir.glob("*.png"):
        old.unlink()

    lines: list[str] = [
        "# Results: our numbers beside the paper's", "",
        "<!-- generated by `python experiments/make_results.py` from experiments/out/; "
        "do not edit by hand -->", "",
        "Reproduction of Borsboom et al., *Control and Design Optimization of an Electric "
        "Vehicle Transmission Using Analytical Modeling Methods* (Tables 1-3, Results, "
        "Validation) with evtx-jax, plus studies the paper does not run. Every number of ours "
        "below is read from the run outputs under `experiments/out/` by "
        "`experiments/make_results.py`; the paper's numbers are constants in that script. "
        "Regenerate with:", "",
        "```bash", "bash experiments/run_all.sh           # every run, then this document",
        "python experiments/make_results.py    # only this document, from the runs present",
        "```", ""]
    pp_runs = section_table3(out, lines, TABLE3_PRESET_RUNS, "pp_fgt_baseline",
                   "## Paper Table 3 on the paper's problem (`+preset=paper`)",
                   "The CADC with the 150 km/h motorway, the launch rule with a_launch = 10 km/h/s "
                   "(355 FGT, 65,541 2GT static designs: docs/design-space.md) and the motor map "
                   "read as motor + inverter loss, as the evidence says the paper did "
                   "(docs/models.md, \"Paper discrepancies\"). The older rows on our CADC "
                   "(Motorway 130) follow.")
    section_preset_targets(out, pp_runs, lines)
    runs = section_table3(out, lines, heading="## Paper Table 3 on our CADC (Motorway 130, defaults)")
    section_counts_and_savings(out, runs, lines)
    section_paper_designs(out, runs, lines)
    lines += DEVIATIONS_MARKER
    section_nedc(out, lines)
    section_studies(out, figdir, lines)
    section_nspeed(out, figdir, lines)
    section_figures(out, figdir, lines)
    section_3gt_full(RUN_3GT, lines, out)
    section_missions(out, figdir, lines)
    section_sizing(out, figdir, lines)
    text = "\n".join(lines)
    text = text.replace("\n".join(DEVIATIONS_MARKER), deviations(out, runs))
    (docs / "results.md").write_text(text.rstrip() + "\n")
    print(f"wrote {docs / 'results.md'} and {len(list(figdir.glob('*.png')))} figure(s) in {figdir}")
    return 0


# ---------------------------------------------------------------- issue 13: the full 3GT grid
def _time_v(path: Path) -> dict:
    """Peak RSS [kB], wall [s], user and system CPU [s] from a ``/usr/bin/time -v`` log."""
    out = {}
    if not path.is_file():
        return out
    for line in path.read_text(errors="replace").splitlines():
        line = line.strip()
        if line.startswith("Maximum resident set size (kbytes):"):
            out["rss_kb"] = int(line.rsplit(":", 1)[1])
        elif line.startswith("Elapsed (wall clock) time"):
            t = line.rsplit(" ", 1)[1].split(":")
            out["wall_s"] = sum(float(x) * 60 ** i for i, x in enumerate(reversed(t)))
        elif line.startswith("User time (seconds):"):
            out["user_s"] = float(line.rsplit(":", 1)[1])
        elif line.startswith("System time (seconds):"):
            out["sys_s"] = float(line.rsplit(":", 1)[1])
    return out


def section_3gt_full(run: Path, lines: list[str], out: Path | None = None) -> None:
    """The full-resolution 3GT grid swept as shards (benchmarks/run_3gt_full_shards.sh)."""
    lines += ["## Full-resolution 3GT sweep through shards (issue #13)", "",
              "The full three-gear grid (teeth step 1, ratios in [1, 5], N_t = 17, CADC, analytic "
              "gearbox, `constraints=paper`, float32) as shards run one after the other on the "
              "2-core development VM, then merged (`bash benchmarks/run_3gt_full_shards.sh "
              "runs/3gt_full 4`; peak RSS and times by `/usr/bin/time -v`). The times are the "
              "machine's as it was: other jobs may have shared its two cores with a shard (the "
              "note of the run says which); benchmarks/README.md has quiet-machine figures.", ""]
    shard_dirs = sorted((run / "shards").glob("*/"), key=lambda d: int(d.name)) \
        if (run / "shards").is_dir() else []
    merged = load(run / "merged")
    if not shard_dirs:
        rel = run.relative_to(ROOT) if run.is_relative_to(ROOT) else run
        lines += [f"Not run since the last change of the defaults (no `{rel}`): `bash "
                  f"benchmarks/run_3gt_full_shards.sh {rel} 4`, ~1 h on the 2-core machine.", ""]
        return
    rows = ["| shard | designs | feasible | evaluation | designs/s | process wall | peak RSS |",
            "|---|---|---|---|---|---|---|"]
    tot_eval = tot_n = 0.0
    max_rss = 0
    for d in shard_dirs:
        s = load(d)
        tv = _time_v(run / f"shard_{d.name}.err")
        if s is None:
            rows.append(f"| {d.name} | not finished | | | | | |")
            continue
        ev = float(s["timing_s"]["evaluate"])
        tot_eval += ev
        tot_n += s["n_evaluated"]
        max_rss = max(max_rss, tv.get("rss_kb", 0))
        rows.append(f"| {d.name} | {s['n_evaluated']:,} | {s['n_feasible']:,} | {ev:,.0f} s | "
                    f"{s['n_evaluated'] / ev:,.0f} | {tv.get('wall_s', float('nan')):,.0f} s | "
                    f"{tv.get('rss_kb', 0) / 1024:,.0f} MiB |")
    lines += rows + [""]
    if merged is None:
        lines += ["The merge has not run (not every shard is finished): the grid's optimum is not "
                  "known yet.", ""]
        return
    b = merged["best"]
    t = b["teeth"]
    tm = _time_v(run / "merge.err")
    lines += ["| figure | value |", "|---|---|",
              f"| candidates | {merged['n_candidates']:,} |",
              f"| pass top speed and gradeability | {merged['n_static_feasible']:,} |",
              f"| pass the lossless prefilter (evaluated) | {merged['n_evaluated']:,} |",
              f"| feasible on the cycle | {merged['n_feasible']:,} |",
              f"| optimum | {'/'.join(str(g) for g in t['gears'])} over {t['pinion']}, final drive "
              f"{t['final_drive']}/{t['pinion']} (ratios "
              f"{', '.join(f'{r:.3f}' for r in b['ratios']['gears'])}; "
              f"{b['ratios']['final_drive']:.3f}) |",
              f"| E_ac | {b['energy_kwh']:.4f} kWh ({b['battery_wh_per_km']:.1f} Wh/km at the "
              f"battery, {b['n_shifts']} shifts, gearbox {b['gearbox_mass_kg']:.1f} kg) |",
              f"| evaluation, all shards | {tot_eval:,.0f} s for {tot_n:,.0f} designs = "
              f"{tot_n / tot_eval:,.0f} designs/s, {1e3 * tot_eval / tot_n:.2f} ms per design |",
              f"| peak RSS | {max_rss / 1024:,.0f} MiB of a shard; merge "
              f"{tm.get('rss_kb', 0) / 1024:,.0f} MiB, {tm.get('wall_s', float('nan')):,.0f} s |",
              ""]
    two = load(out / "table3" / "2gt_paper") if out is not None else None
    if two is not None:             # the same problem (CADC, constraints=paper) with two gears
        e2 = two["best"]["energy_kwh"]
        d = pct(b["energy_kwh"], e2)
        t2 = two["best"]["teeth"]
        lines += [f"Against the 2GT optimum of the same problem "
                  f"({design_str(t2['gears'], t2['final_drive'], t2['pinion'])}, {e2:.4f} kWh, "
                  f"{two['best']['gearbox_mass_kg']:.1f} kg, `table3/2gt_paper`): the best "
                  f"three-gear design is {f(d, 3, True)} %"
                  + (f" **worse**: the third pair adds gearbox mass ({b['gearbox_mass_kg']:.1f} "
                     f"against {two['best']['gearbox_mass_kg']:.1f} kg), losses of members that "
                     f"turn whenever the car moves (the extra gear's churning, one more idle "
                     f"synchronizer) and shift energy ({b['n_shifts']} against "
                     f"{two['best']['n_shifts']} shifts), more than the finer ratio spread saves "
                     "on this cycle; the split between these terms is not broken down here."
                     if d > 0 else " better."), ""]


# ---------------------------------------------------------------- issue 12: the optimizer
NSPEED_BEGIN = "<!-- nspeed: generated by make_results.py --only nspeed -->"
NSPEED_END = "<!-- /nspeed -->"
NSPEED_RUNS = [  # (run dir under nspeed/, label, grid)
    ("sweep_fgt", "FGT, exhaustive sweep", "full (step 1, [1, 5])"),
    ("opt_fgt", "FGT, optimizer", "full (step 1, [1, 5])"),
    ("sweep_2gt", "2GT, exhaustive sweep", "full (step 1, [1, 5])"),
    ("opt_2gt", "2GT, optimizer", "full (step 1, [1, 5])"),
    ("sweep_3gt", "3GT, exhaustive sweep (`transmission=3gt`)", "coarse (step 3, [1, 4])"),
    ("opt_3gt", "3GT, optimizer", "full (step 1, [1, 5])"),
    ("opt_4gt", "4GT, optimizer", "full (step 1, [1, 5])"),
]


def _nspeed_best(s: dict) -> dict:
    return s.get("integer") or s["best"]


def section_nspeed(out: Path, figdir: Path, lines: list[str]) -> None:
    """N-speed transmissions: the optimizer against the exhaustive sweeps, the saving per
    added gear, and the motor-sizing co-design (experiments/nspeed.sh, codesign_motor.sh)."""
    d = out / "nspeed"
    lines += [NSPEED_BEGIN, "## N-speed transmissions and co-design with the optimizer", "",
              "Gradient-based search (`python -m evtx_jax.optimize`, issue 12): multi-start "
              "optax on the relaxed E_ac (envelope theorem through the DP), then exact "
              "evaluation of the integer neighbourhood. Runs: `bash experiments/nspeed.sh`; "
              "design evaluations count a gradient evaluation as one and include the "
              "coarse sweep of the starts and the rounding. The 3GT optimizer row is compared with "
              "the coarse exhaustive 3GT sweep and, where it has been run, with the exhaustive "
              "sweep of its own full grid through shards (issue 13; 2.7 million designs); the "
              "4GT grid is not swept.", "",
              "| run | grid | design (teeth) | ratios | E_ac [kWh] | vs exhaustive [%] | "
              "design evaluations | of the sweep's [%] |", "|---|---|---|---|---:|---:|---:|---:|"]
    best_per_n: dict = {}
    for key, label, grid in NSPEED_RUNS:
        s = load(d / key)
        if s is None:
            lines.append(f"| {label} | {grid} | missing: `bash experiments/nspeed.sh` | | | | | |")
            continue
        b = _nspeed_best(s)
        nt = b["teeth"]["pinion"]
        g, fd = b["teeth"]["gears"], b["teeth"]["final_drive"]
        e = b["energy_kwh"]
        ref = s.get("reference") or {}
        n_ev = s["evaluations"]["total"] if "evaluations" in s else s.get("n_evaluated")
        share = ref.get("evaluations_pct") if key.startswith("opt") else None
        lines.append(f"| {label} | {grid} | {design_str(g, fd, nt)} | {ratio_str(g, fd, nt)} | "
                     f"{e:.4f} | {f(ref.get('gap_pct'), 4, True) if ref else '-'} | "
                     f"{n_ev:,} | {f(share, 2) if share is not None else '-'} |")
        n = len(g)
        if n not in best_per_n or e < best_per_n[n][0]:
            best_per_n[n] = (e, label)
    full3 = load(RUN_3GT / "merged")
    if full3 is not None:           # the full 3GT grid, swept through shards (issue 13)
        b = full3["best"]
        nt = b["teeth"]["pinion"]
        g, fd = b["teeth"]["gears"], b["teeth"]["final_drive"]
        e = b["energy_kwh"]
        o3 = load(d / "opt_3gt")
        gap = pct(_nspeed_best(o3)["energy_kwh"], e) if o3 else None
        lines.append(f"| 3GT, exhaustive sweep through 4 shards (`{RUN_3GT.name}`) | full (step 1, "
                     f"[1, 5]) | {design_str(g, fd, nt)} | {ratio_str(g, fd, nt)} | {e:.4f} | - | "
                     f"{full3['n_evaluated']:,} | 100 |")
        if gap is not None:
            lines += ["", f"The 3GT optimizer's design is {f(gap, 4, True)} % from the optimum "
                      "of the full 3GT grid (the same grid, swept exhaustively)."]
        if 3 not in best_per_n or e < best_per_n[3][0]:
            best_per_n[3] = (e, "3GT full sweep")
    lines += ["", "Saving per added gear (best design found for each N, any of the rows above):", "",
              "| gears | E_ac [kWh] | vs one gear less [%] | vs FGT [%] |", "|---:|---:|---:|---:|"]
    ns = sorted(best_per_n)
    for i, n in enumerate(ns):
        e = best_per_n[n][0]
        prev = best_per_n[ns[i - 1]][0] if i else None
        lines.append(f"| {n} | {e:.4f} | {f(pct(e, prev), 3, True)} | "
                     f"{f(pct(e, best_per_n[ns[0]][0]), 3, True)} |")
    lines.append("")
    section_codesign(out, figdir, lines)
    lines += [NSPEED_END, ""]


def section_codesign(out: Path, figdir: Path, lines: list[str]) -> None:
    """Ratios and motor scale together (FGT): the joint optimum and E_ac*(k_m)."""
    c = out / "codesign"
    joint = load(c / "joint")
    jobs = sorted((c / "tradeoff").glob("[0-9]*")) if (c / "tradeoff").is_dir() else []
    pts = []
    for j in jobs:
        s = load(j)
        if s is not None:
            b = s["integer"]
            pts.append((b["parameters"].get("motor_scale", 1.0), b["energy_kwh"], b))
    lines += ["### Co-design: gear ratios and motor size (FGT)", "",
              "The motor scale k_m scales T_max, P_max and the loss map (P_loss'(omega, k_m T) ="
              " k_m P_loss(omega, T), linear active-length scaling); the shafts are sized for "
              "k_m T_max. The motor's own mass is not changed with k_m (no mass model). "
              "Run: `bash experiments/codesign_motor.sh`.", ""]
    if not pts or joint is None:
        lines += ["missing: `bash experiments/codesign_motor.sh`", ""]
        return
    pts.sort(key=lambda p: p[0])
    lines += ["| k_m | best FGT (teeth) | E_ac [kWh] | total ratio |", "|---:|---|---:|---:|"]
    for k, e, b in pts:
        g, fd, nt = b["teeth"]["gears"], b["teeth"]["final_drive"], b["teeth"]["pinion"]
        lines.append(f"| {k:.3f} | {design_str(g, fd, nt)} | {e:.4f} | {g[0] * fd / nt ** 2:.3f} |")
    jb = joint["integer"]
    kj = jb["parameters"]["motor_scale"]
    g, fd, nt = jb["teeth"]["gears"], jb["teeth"]["final_drive"], jb["teeth"]["pinion"]
    lines += [f"| **joint: {kj:.3f}** | {design_str(g, fd, nt)} | {jb['energy_kwh']:.4f} | "
              f"{g[0] * fd / nt ** 2:.3f} |", ""]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label="ratios optimised at fixed k_m")
    ax.plot([kj], [jb["energy_kwh"]], "r*", ms=12, label="joint optimum (ratios + k_m)")
    ax.set_xlabel("motor scale k_m (T_max = k_m 287 N m)")
    ax.set_ylabel("E_ac on the CADC [kWh]")
    ax.legend(fontsize=8)
    ax.set_title("FGT co-design: energy against motor size", fontsize=9)
    fig.savefig(figdir / "codesign_motor.png", dpi=130, bbox_inches="tight")
    plt.close(fig)
    lines += ["![FGT co-design: E_ac of the best ratios against the motor scale, and the "
              "joint optimum](figures/codesign_motor.png)", ""]


def update_section(docs: Path, out: Path) -> None:
    """Rewrite only the N-speed section of docs/results.md (appended if absent)."""
    figdir = docs / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    lines: list[str] = []
    section_nspeed(out, figdir, lines)
    block = "\n".join(lines).rstrip()
    path = docs / "results.md"
    text = path.read_text() if path.is_file() else ""
    if NSPEED_BEGIN in text and NSPEED_END in text:
        head, rest = text.split(NSPEED_BEGIN, 1)
        tail = rest.split(NSPEED_END, 1)[1]
        text = head + block + tail
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)
    print(f"updated the N-speed section of {path}")


DEVIATIONS_MARKER = ["<!-- deviations -->", ""]


def deviations(out: Path, runs: dict) -> str:
    pp_base = load(out / "table3" / "pp_fgt_baseline")
    """Why our numbers differ from the paper's (prose by hand, numbers from the runs)."""
    from evtx_jax.report.aggregate import collect

    L = ["### Why our numbers differ from the paper's", ""]
    base, fp, fl, fn = (runs.get(k) for k in ("fgt_baseline", "fgt_paper",
                                               "fgt_launch_peak_accel", "fgt_none"))
    if base:
        e = base["best"]["energy_kwh"]
        L.append(f"* **Absolute energy.** Our baseline E_ac is {e:.3f} kWh against the paper's "
                 f"{PAPER['baseline']['energy']:.2f} kWh ({pct(e, PAPER['baseline']['energy']):+.1f} %); "
                 f"our battery energy {base['best']['battery_energy_kwh']:.3f} kWh. The offset is "
                 "common to every design (the vehicle, motor map and cycle are the same for all), "
                 "so the comparison that matters is each row against its own baseline (the "
                 "\"vs baseline\" columns). Most of it is the problem definition, not the "
                 "model: on the paper's problem (`+preset=paper`: the CADC with the 150 km/h "
                 "motorway, the motor map read as motor + inverter loss) the same baseline "
                 "design gives " + (f"{pp_base['best']['energy_kwh']:.4f} kWh "
                 f"({pct(pp_base['best']['energy_kwh'], PAPER['baseline']['energy']):+.2f} %)"
                 if pp_base else "(run `bash experiments/paper_table3.sh preset`)")
                 + " (the first table above; docs/models.md 13.1).")
        pb_ = PAPER["baseline"]
        g_b, f_b = pb_["gears"][0] / PAPER_PINION, pb_["fd"] / PAPER_PINION
        L.append(f"* **Baseline ratios.** Table 3 gives the baseline as "
                 f"{design_str(pb_['gears'], pb_['fd'], PAPER_PINION)} "
                 f"({g_b:.3f}, {f_b:.3f}); the Validation text gives "
                 f"gamma_1 ~ {PAPER_BASELINE_TEXT[0]}, gamma_fd ~ {PAPER_BASELINE_TEXT[1]}. We "
                 "evaluate the Table 3 teeth (a paper inconsistency; the overall ratios "
                 f"{g_b * f_b:.3f} and {PAPER_BASELINE_TEXT[0] * PAPER_BASELINE_TEXT[1]:.3f} "
                 "are close).")
    if fp:
        n = fp["n_feasible"]
        L.append(f"* **Gradeability as printed does not bind.** The printed rule "
                 f"gamma_1 gamma_fd >= g r_w m_v (c_r cos b + sin b) / T_max at "
                 f"{PAPER_BETA_MAX_DEG} deg leaves {fp['n_static_feasible']:,} of "
                 f"{fp['n_candidates']:,} candidates and {n:,} are feasible on the CADC "
                 f"(paper: {PAPER_FEASIBLE['fgt']}); the cycle's own peak acceleration is the "
                 "tighter demand, so the printed rule changes nothing"
                 + (" and its optimum is the unconstrained one" if fn and fn["best"]["teeth"] == fp["best"]["teeth"] else "")
                 + f". The paper's {PAPER_FEASIBLE['fgt']} designs and its "
                 f"{design_str(PAPER['fgt_constr']['gears'], PAPER['fgt_constr']['fd'], PAPER_PINION)} optimum are "
                 "only reachable with a stronger rule; `constraints=launch_peak_accel` "
                 "(launch on the slope *with* a_max, see `evtx_jax/codesign/designspace.py`) is the one "
                 "we found that binds"
                 + (f": {fl['n_feasible']:,} feasible designs, optimum "
                    f"{design_str(fl['best']['teeth']['gears'], fl['best']['teeth']['final_drive'], fl['best']['teeth']['pinion'])}."
                    if fl else "."))
    shb = out / "models" / "shaft_sizing_baseline"
    sh = out / "models" / "shaft_sizing"
    by = {}
    if shb.is_dir() and any(shb.rglob("summary.json")):
        by = {dict(r["overrides"]).get("gearbox.layout.shaft_sizing"): r for r in collect(shb)}
    sweep_paper_failed = False
    if sh.is_dir() and any(sh.rglob("summary.json")):
        sweep_paper_failed = any(dict(r["overrides"]).get("gearbox.layout.shaft_sizing") == "paper"
                                 and r["status"] == "no result" for r in collect(sh))
    if "tau_allow" in by and "paper" in by:
        a, b = by["tau_allow"], by["paper"]
        L.append(f"* **Gearbox mass: model choice.** Our shafts are sized for an allowable "
                 f"torsional stress (`gearbox.layout.shaft_sizing=tau_allow`, {tau_mpa(shb):.0f} MPa): the baseline "
                 f"reducer's gearbox weighs {a['gearbox_mass_kg']:.1f} kg. With the printed "
                 f"sigma_s = {PAPER_SIGMA_S_MPA} MPa (`shaft_sizing=paper`) the same reducer weighs "
                 f"{b['gearbox_mass_kg']:.0f} kg"
                 + (f" and cannot follow the CADC any more" if b["status"] == "infeasible" else
                    f" and needs E_ac = {b['energy_kwh']:.3f} kWh ({b['delta_energy_pct']:+.1f} %)")
                 + ("; in the sweep no design at all follows the CADC with those shafts" if sweep_paper_failed else "")
                 + f". The printed stress is {tau_ratio(shb)} times below our allowable stress "
                 "for steel shafts and would make Table 3 impossible, so we read it as a "
                 "misprint and size the shafts physically (model choice; see the shaft-sizing "
                 "studies below).")
    ref = next((out / "table3" / n for n in ("fgt_paper", "fgt_launch_peak_accel", "fgt_none")
                if runs.get(n)), None)
    if ref is not None:
        import math

        cfg = run_config(ref)
        v, m = cfg["vehicle"], cfg["motor"]
        amax = cycle_a_max(ref)
        rmT = float(v["wheel_radius_m"]) * float(v["mass_kg"]) / float(m["max_torque_nm"])
        g, cr = float(v.get("gravity_ms2", 9.81)), float(v["rolling_resistance"])
        need_flat = rmT * (g * cr + amax)                   # launch at a_max on the flat
        b = math.radians(PAPER_BETA_MAX_DEG)
        need_launch = rmT * (g * (cr * math.cos(b) + math.sin(b)) + amax)
        need_printed = rmT * g * (cr * math.cos(b) + math.sin(b))
        pn, pc, p2 = PAPER["fgt_none"], PAPER["fgt_constr"], PAPER["2gt"]
        G = lambda p: p["gears"][0] * p["fd"] / PAPER_PINION ** 2  # noqa: E731
        a_paper = G(pn) / rmT - g * cr
        L.append(f"* **The paper's unconstrained optimum cannot follow our CADC.** Its "
                 f"{design_str(pn['gears'], pn['fd'], PAPER_PINION)} has gamma_1 gamma_fd = "
                 f"{G(pn):.3f}; at T_max = {float(m['max_torque_nm']):.0f} N m it accelerates the "
                 f"{float(v['mass_kg']):.0f} kg car at most {a_paper:.3f} m/s^2 on the flat, while our "
                 f"CADC (`cycle.scheme={cfg['cycle'].get('scheme')}`) peaks at "
                 f"a_max = {amax:.3f} m/s^2 (needs gamma_1 gamma_fd >= {need_flat:.3f}). So the "
                 "paper's cycle data or its a_max differed from ours (missing data), and every "
                 "design below that product is infeasible here: this is why our unconstrained "
                 "optimum sits on the cycle-feasibility edge at a higher ratio than the paper's.")
        L.append(f"* **Which gradeability rule the paper used.** The printed rule needs "
                 f"gamma_1 gamma_fd >= {need_printed:.3f} at {PAPER_BETA_MAX_DEG} deg, far below "
                 f"what the cycle already demands ({need_flat:.3f}), so as printed it cannot bind "
                 f"and cannot produce the paper's {PAPER_NONE_VS_CONSTR_PCT} % penalty. Launching on the slope with the "
                 f"cycle's a_max needs {need_launch:.3f}: the paper's 2GT first gear "
                 f"{p2['gears'][0]}/{PAPER_PINION} x {p2['fd']}/{PAPER_PINION} = {G(p2):.3f} sits "
                 f"exactly on that bound with our data, and its constrained FGT "
                 f"{design_str(pc['gears'], pc['fd'], PAPER_PINION)} = {G(pc):.3f} just below it. "
                 "We therefore take `constraints=launch_peak_accel` as the paper's effective rule "
                 "(a paper inconsistency between the printed formula and the results); the "
                 "constrained FGT optimum differs from the paper's by a few teeth along the same "
                 "hyperbola, where E_ac is flat (see \"The paper's optima in our model\").")
    t2p, t2l = runs.get("2gt_paper"), runs.get("2gt_launch_peak_accel")
    if t2p and t2l and fp and fl:
        sp = pct(t2p["best"]["energy_kwh"], fp["best"]["energy_kwh"])
        sl = pct(t2l["best"]["energy_kwh"], fl["best"]["energy_kwh"])
        same = t2p["best"]["teeth"] == t2l["best"]["teeth"]
        txt = (f"* **The 2GT saving depends on the FGT it is compared with.** Against the FGT of "
               f"the printed rule (which that rule does not constrain) our 2GT saves "
               f"{-sp:.2f} % (paper: {PAPER_2GT_SAVING_PCT} %); against the FGT of the launch rule "
               f"it saves {-sl:.2f} %. ")
        if same:
            txt += ("The 2GT optimum is the same design under both rules: its first gear carries "
                    "the gradeability demand and the second gear the cruising, so the 2GT pays "
                    "almost nothing for gradeability")
            inc = out / "studies" / "inclination_2gt"
            if inc.is_dir() and any(inc.rglob("summary.json")):
                es = [r["energy_kwh"] for r in collect(inc) if r["energy_kwh"] is not None]
                if len(es) > 1:
                    txt += (f" (2GT gradeability study: {100 * (max(es) - min(es)) / min(es):.2f} % "
                            "between the lightest and the heaviest demand)")
            txt += (". In our model the paper's saving is matched only by the pairing in which "
                    "the rule constrains neither transmission; with the binding launch rule on "
                    "both, the saving is larger. The paper does not let us tell which pairing "
                    "its number is (missing data).")
        L.append(txt)
    sc = out / "models" / "scheme"
    if sc.is_dir() and any(sc.rglob("summary.json")):
        rr = {dict(r["overrides"]).get("cycle.scheme"): r for r in collect(sc)}
        if "euler_forward" in rr and "midpoint" in rr and rr["midpoint"]["energy_kwh"]:
            L.append(f"* **Discretisation matters at the percent level.** With the midpoint rule (the default) "
                     f"instead of the paper's Euler forward the FGT optimum needs "
                     f"{rr['midpoint']['energy_kwh']:.3f} kWh instead of "
                     f"{rr['euler_forward']['energy_kwh']:.3f} kWh "
                     f"({pct(rr['midpoint']['energy_kwh'], rr['euler_forward']['energy_kwh']):+.2f} %): the same order as the "
                     "differences between the Table 3 rows, so absolute E_ac values from "
                     "different codes are only comparable with the same scheme and cycle data.")
    if fp and fl:
        d1 = pct(fp["best"]["energy_kwh"], runs["fgt_none"]["best"]["energy_kwh"]) if fn else None
        if d1 is not None and fp["best"]["energy_kwh"] == runs["fgt_none"]["best"]["energy_kwh"]:
            L.append("* **Float32 round-off.** Our sweeps run in float32 (`sweep.precision`): "
                     "the same design evaluated in two sweeps that differ only in the gradeability "
                     "rule (`fgt_paper`, `fgt_none`, batched in different chunks) has the same "
                     "E_ac to the last digit here; float32 against float64 differs by a few 1e-6 "
                     "(benchmarks/README.md), so designs closer than that are ties.")
        else:
            L.append(f"* **Float32 round-off.** Our sweeps run in float32 (`sweep.precision`): the "
                     f"same design evaluated in two sweeps that differ only in the gradeability rule "
                     f"(`fgt_paper`, `fgt_none`) differs by {f(d1, 4, True)} % in E_ac (the chunks "
                     "are batched differently); designs closer than that are ties.")
    tcfg = (run_config(out / "table3" / "fgt_paper") or {}).get("transmission", {})
    grid = (f"gamma in [{tcfg.get('ratio_min')}, {tcfg.get('ratio_max')}] step "
            f"1/{tcfg.get('pinion_teeth')}") if tcfg else "the integer teeth grid"
    L.append("* **Feasible-design counts.** Our counts come from our enumeration: the teeth grid "
             f"{grid}, the top-speed bound, the gradeability rule, and the "
             "cycle feasibility that the evaluation decides (the motor follows every step in "
             f"some gear). The paper does not say how its {PAPER_FEASIBLE['fgt']} and "
             f"{PAPER_FEASIBLE['2gt']:,} were counted "
             "(e.g. whether v_max and a_max were checked with or without the gearbox losses and "
             "mass), so the counts are not expected to match; missing data.")
    L.append("")
    return "\n".join(L)


def tau_mpa(study: Path) -> float:
    cfg = next((run_config(p.parent.parent) for p in sorted(study.rglob(".hydra/config.yaml"))), None)
    return float(cfg["gearbox"]["layout"]["tau_allow"]) / 1e6


def tau_ratio(study: Path) -> str:
    return f"{tau_mpa(study) / PAPER_SIGMA_S_MPA:.0f}"


def _design_label(r: dict) -> str:
    from evtx_jax.report.aggregate import _design_label as dl

    return dl(r)


if __name__ == "__main__":
    sys.exit(main())
