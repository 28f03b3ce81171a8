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
PAPER_NEDC = {"battery_kwh": 1.37, "wh_per_km": 125.7, "oem_wh_per_km": 126.0}
PAPER_2GT_SAVING_PCT = 0.8        # 2GT vs the constrained FGT (Results)
PAPER_NONE_VS_CONSTR_PCT = 2.2    # unconstrained vs constrained FGT (Results)
PAPER_NONE_INCLINATION_DEG = 5.0  # what the unconstrained FGT optimum can climb (Results)
PAPER_BETA_MAX_DEG = 7.5          # Table 2
PAPER_BASELINE_TEXT = (1.88, 4.24)  # Validation: "gamma_1 ~ 1.88, gamma_fd ~ 4.24"

# ---------------------------------------------------------------- our runs
TABLE3_RUNS = [  # (key of PAPER, run dir under table3/, our label, the script part)
    ("baseline", "fgt_baseline", "FGT baseline (evaluate 31/17, 74/17)", "baseline"),
    ("fgt_constr", "fgt_paper", "FGT, gradeability as printed (`constraints=paper`)", "fgt"),
    ("fgt_constr", "fgt_launch_peak_accel",
     "FGT, launch on the slope at a_max (`constraints=launch_peak_accel`)", "fgt"),
    ("fgt_none", "fgt_none", "FGT, no gradeability (`constraints=none`)", "fgt"),
    ("2gt", "2gt_paper", "2GT, full grid (`constraints=paper`)", "2gt"),
    ("2gt", "2gt_paper_step2", "2GT, every 2nd tooth (`teeth_step=2`, `constraints=paper`)",
     "2gt_coarse"),
]
PAPER_DESIGN_RUNS = [("fgt_constr", "paper_design_fgt_constr"),
                     ("fgt_none", "paper_design_fgt_none"), ("2gt", "paper_design_2gt")]

STUDIES = [  # (dir under out/, title, what it answers, command)
    ("studies/inclination_fgt", "Gradeability demand, FGT",
     "How much energy does each degree of required launch gradeability cost, and which "
     "design does each demand pick? (`constraints=launch_peak_accel`, so the demand binds)",
     "bash experiments/study_inclination.sh fgt"),
    ("studies/inclination_2gt", "Gradeability demand, 2GT (teeth_step=3)",
     "The same for the two-gear transmission, on every third tooth count (a coarser grid "
     "than the paper's, to keep it to minutes on a CPU).",
     "bash experiments/study_inclination.sh 2gt"),
    ("studies/cycles_fgt", "Drive cycle, FGT",
     "Does the optimal reducer depend on the mission? CADC, WLTC class 3b, NEDC, and the "
     "CADC with the 150 km/h motorway part (compare Wh/km across cycles; E_ac is per cycle).",
     "bash experiments/study_cycles.sh fgt"),
    ("studies/cycles_2gt", "Drive cycle, 2GT (teeth_step=3)",
     "The same for the 2GT on every third tooth count.",
     "bash experiments/study_cycles.sh 2gt"),
    ("studies/pinion_fgt", "Pinion teeth N_t, FGT",
     "The paper fixes N_t = 17 (ratio step 1/17). What do 15 and 19 pinion teeth change?",
     "bash experiments/study_pinion.sh fgt"),
    ("studies/pinion_2gt", "Pinion teeth N_t, 2GT (teeth_step=3)",
     "The same for the 2GT on every third tooth count.",
     "bash experiments/study_pinion.sh 2gt"),
    ("models/shaft_sizing", "Model choice: shaft sizing",
     "`tau_allow` (ours: shafts sized for 40 MPa torsional stress) vs `paper` (the printed "
     "sigma_s = 0.625 MPa): gearbox mass, inertia and churning change with the shafts.",
     "bash experiments/model_choices.sh shaft_sizing"),
    ("models/immersion", "Model choice: oil immersion",
     "Which gears dip into the oil (`final_drive` ours, `all_gears`, `none`): the churning "
     "share of the gearbox loss.",
     "bash experiments/model_choices.sh immersion"),
    ("models/scheme", "Model choice: cycle discretisation",
     "Euler forward (paper, a_k = v_{k+1} - v_k at v_k) vs midpoint (speed and acceleration "
     "at the middle of the step).",
     "bash experiments/model_choices.sh scheme"),
    ("models/map_scaling", "Model choice: motor map scaling",
     "The measured map reaches 280 N m, Table 1 says 287 N m: scale it (`linear`, ours) or "
     "use it as measured (`none`).",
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
    p = run / "summary.json"
    return json.loads(p.read_text()) if p.is_file() else None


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


def pct(a, b) -> float:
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
    from evtx_jax.cycles import load_cycle

    c = cfg["cycle"]
    return float(load_cycle(str(c["name"]), scheme=str(c.get("scheme", "euler_forward"))).a_max)


def inclination_deg(run: Path, gears, fd, nt, accel=0.0) -> float | None:
    """Steepest road [deg] the design launches on (standstill, no acceleration), with
    the run's vehicle and motor: evtx_jax.designspace.max_inclination_deg."""
    cfg = run_config(run)
    if cfg is None:
        return None
    from evtx_jax.designspace import max_inclination_deg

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
    """Copy a figure, downscaled to max_px and palettised to keep the repository small."""
    try:
        from PIL import Image
    except ImportError:
        shutil.copyfile(src, dst)
        return
    with Image.open(src) as im:
        im = im.convert("RGB")
        im.thumbnail((max_px, max_px), Image.LANCZOS)
        im.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(dst, optimize=True)


# ---------------------------------------------------------------- sections
def section_table3(out: Path, lines: list[str]) -> dict:
    T = out / "table3"
    runs = {name: load(T / name) for _, name, _, _ in TABLE3_RUNS}
    base = runs.get("fgt_baseline")
    lines += ["## Paper Table 3: transmission designs on the CADC", "",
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
    for key, name, label, part in TABLE3_RUNS:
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
            pf = PAPER_FEASIBLE.get(tr) if key != "fgt_none" else None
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
    for lab, s in (("printed-rule", fp), ("launch-rule", fl)):
        if two and s:
            rows.append(f"| 2GT{' (teeth_step=2)' if two_name.endswith('step2') else ''} vs "
                        f"{lab} FGT [%] | {-PAPER_2GT_SAVING_PCT:+.1f} (Table 3: "
                        f"{pct(pe['2gt'], pe['fgt_constr']):+.2f}) | "
                        f"{pct(two['best']['energy_kwh'], s['best']['energy_kwh']):+.2f} |")
    for lab, s in (("FGT sweep (printed rule)", fp), ("2GT sweep" + (" (teeth_step=2)" if two_name.endswith("step2") else ""), two)):
        if s and s.get("timing_s"):
            t = s["timing_s"]
            pt = PAPER_TIME_S["fgt" if lab.startswith("FGT") else "2gt"]
            rows.append(f"| computation time, {lab} [s] | {pt:,.0f} (Ryzen 5600X + RTX 3070 Ti) | "
                        f"{t['total']:,.0f} ({t.get('compile') or 0:.0f} compile, "
                        f"{t.get('evaluate') or 0:.0f} evaluate; {s['n_evaluated']:,} designs evaluated; "
                        f"{s['device'].split(' (')[0]}, 2 shared cores) |")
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
                      ("2gt_paper", "our 2GT optimum (1st gear)"),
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
              "| paper's design | our E_ac of it [kWh] | our optimum [kWh] | gap [%] "
              "| battery [Wh/km] | gearbox [kg] | shifts |", "|---|---:|---:|---:|---:|---:|---:|"]
    ours_for = {"fgt_constr": ["fgt_paper", "fgt_launch_peak_accel"], "fgt_none": ["fgt_none"],
                "2gt": ["2gt_paper", "2gt_paper_step2"]}
    for key, name, s in got:
        if s is None:
            continue
        p = PAPER[key]
        b = s["best"]
        opts = [(n, runs.get(n)) for n in ours_for[key] if runs.get(n)]
        if opts:
            n0, o = opts[-1] if key == "fgt_constr" else opts[0]
            oe = o["best"]["energy_kwh"]
            ref = f"{oe:.3f} (`{n0}`)"
            gap = f(pct(b["energy_kwh"], oe), 2, True)
        else:
            ref, gap = "n/a", "n/a"
        lines.append(f"| {p['label']} {design_str(p['gears'], p['fd'], PAPER_PINION)} | "
                     f"{b['energy_kwh']:.3f}{'' if s.get('feasible', True) else ' (INFEASIBLE)'} | "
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
    lines += [
        "The 2012 Leaf reducer (31/17, 74/17) on the NEDC, battery energy with the paper's "
        "fixed inverter (95 %) and battery (97.5 %) efficiencies.", "",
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
        f"| gearbox mass [kg] | - | - | {b['gearbox_mass_kg']:.1f} |", ""]


def section_studies(out: Path, figdir: Path, lines: list[str]) -> list[str]:
    from evtx_jax.aggregate import AggregateError, aggregate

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
                  md.read_text().rstrip(), ""]
        png = d / "aggregate.png"
        if png.is_file():
            shrink_png(png, figdir / f"{name}.png")
            lines += [f"![{title}: E_ac and battery Wh/km of the best design per job]"
                      f"(figures/{name}.png)", ""]
    if notrun:
        lines += ["Not run yet: " + "; ".join(f"{t} (`{c}`)" for t, c in notrun) + ".", ""]
    return [t for t, _ in notrun]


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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-root", default=str(ROOT / "experiments" / "out"))
    ap.add_argument("--docs", default=str(ROOT / "docs"))
    a = ap.parse_args(argv)
    out, docs = Path(a.out_root), Path(a.docs)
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
    runs = section_table3(out, lines)
    section_counts_and_savings(out, runs, lines)
    section_paper_designs(out, runs, lines)
    lines += DEVIATIONS_MARKER
    section_nedc(out, lines)
    section_studies(out, figdir, lines)
    section_figures(out, figdir, lines)
    text = "\n".join(lines)
    text = text.replace("\n".join(DEVIATIONS_MARKER), deviations(out, runs))
    (docs / "results.md").write_text(text.rstrip() + "\n")
    print(f"wrote {docs / 'results.md'} and {len(list(figdir.glob('*.png')))} figure(s) in {figdir}")
    return 0


DEVIATIONS_MARKER = ["<!-- deviations -->", ""]


def deviations(out: Path, runs: dict) -> str:
    """Why our numbers differ from the paper's (prose by hand, numbers from the runs)."""
    from evtx_jax.aggregate import collect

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
                 "\"vs baseline\" columns). The paper does not publish its motor map, its "
                 "digitised cycle or its E_ac bookkeeping (motor input vs battery, regeneration "
                 "split), so the offset cannot be traced further: missing data.")
        L.append(f"* **Baseline ratios.** Table 3 gives the baseline as 31/17 and 74/17 "
                 f"({31 / 17:.3f}, {74 / 17:.3f}); the Validation text gives "
                 f"gamma_1 ~ {PAPER_BASELINE_TEXT[0]}, gamma_fd ~ {PAPER_BASELINE_TEXT[1]}. We "
                 "evaluate the Table 3 teeth (a paper inconsistency; the overall ratios "
                 f"{31 * 74 / 17 ** 2:.3f} and {PAPER_BASELINE_TEXT[0] * PAPER_BASELINE_TEXT[1]:.3f} "
                 "are close).")
    if fp:
        n = fp["n_feasible"]
        L.append(f"* **Gradeability as printed does not bind.** The printed rule "
                 f"gamma_1 gamma_fd >= g r_w m_v (c_r cos b + sin b) / T_max at "
                 f"{PAPER_BETA_MAX_DEG} deg leaves {fp['n_static_feasible']:,} of "
                 f"{fp['n_candidates']:,} candidates and {n:,} are feasible on the CADC "
                 f"(paper: {PAPER_FEASIBLE['fgt']}); the cycle's own peak acceleration is the "
                 "tighter demand, so the printed rule changes nothing and its optimum is the "
                 "unconstrained one. The paper's 355 designs and its 55/17 x 38/17 optimum are "
                 "only reachable with a stronger rule; `constraints=launch_peak_accel` "
                 "(launch on the slope *with* a_max, see `evtx_jax/designspace.py`) is the one "
                 "we found that binds"
                 + (f": {fl['n_feasible']:,} feasible designs, optimum "
                    f"{design_str(fl['best']['teeth']['gears'], fl['best']['teeth']['final_drive'], fl['best']['teeth']['pinion'])}."
                    if fl else "."))
    sh = out / "models" / "shaft_sizing"
    if (sh / "summary.json").exists() or any(sh.rglob("summary.json")) if sh.is_dir() else False:
        rows = collect(sh)
        by = {dict(r["overrides"]).get("gearbox.layout.shaft_sizing"): r for r in rows}
        if "tau_allow" in by and "paper" in by:
            a, b = by["tau_allow"], by["paper"]
            L.append(f"* **Gearbox mass: model choice.** Our shafts are sized for an allowable "
                     f"torsional stress (tau_allow = 40 MPa): the FGT optimum's gearbox weighs "
                     f"{a['gearbox_mass_kg']:.1f} kg. With the printed sigma_s = 0.625 MPa "
                     f"(`gearbox.layout.shaft_sizing=paper`) it weighs {b['gearbox_mass_kg']:.1f} kg "
                     f"and the optimum moves to {_design_label(b)} at {b['energy_kwh']:.3f} kWh "
                     f"({b['delta_energy_pct']:+.2f} % against ours). The printed value is "
                     "physically implausible for steel shafts, so we default to the sized "
                     "shafts; see the shaft-sizing study below.")
    L.append("* **Feasible-design counts.** Our counts come from our enumeration: the teeth grid "
             "gamma in [1, 5] step 1/17, the top-speed bound, the gradeability rule, and the "
             "cycle feasibility that the evaluation decides (the motor follows every step in "
             "some gear). The paper does not say how its 355 and 65,820 were counted "
             "(e.g. whether v_max and a_max were checked with or without the gearbox losses and "
             "mass), so the counts are not expected to match; missing data.")
    L.append("")
    return "\n".join(L)


def _design_label(r: dict) -> str:
    from evtx_jax.aggregate import _design_label as dl

    return dl(r)


if __name__ == "__main__":
    sys.exit(main())
