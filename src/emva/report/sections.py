"""The sections of ``emva report``, each a function of the parameters only.

Each ``compute_*`` returns a :class:`SectionOutput`; figures stay matplotlib
figures until the report saves them. Settings have a quick and a full
variant (the full grids match the paper's).
"""

from __future__ import annotations

import html
import math

import numpy as np

from ..params import SCHEMA, Params
from ._base import Figure, Section, SectionOutput, Table
from .section_atlas import compute_atlas

# -- model and parameters (Table I) -------------------------------------------


def compute_model(params: Params, settings: dict) -> SectionOutput:
    rows = []
    for section in ("plant", "friction", "impact", "magnet", "control", "target", "coil",
                    "sensor"):
        for key in SCHEMA[section]:
            value = params[f"{section}.{key.name}"]
            if key.name == "table" and not value:
                continue
            rows.append([f"{section}.{key.name}", value, key.unit, key.doc])
    prov = params["meta.provenance"] or "given by the user's parameter file"
    # where the values came from is on the page's header: the cached text
    # depends on the values only
    name = params["meta.name"]
    text = [
        (f"Parameter set: <b>{html.escape(name)}</b>, digest " if name else
         "Parameter set digest ") + f"<code>{params.digest()}</code>.",
        f"Provenance: {html.escape(prov)}.",
        "Model (eqs. 1-5): m dv/dt = -k (x - x0) - Ff(v) + u on x_min &le; x &le; x_max, "
        "x0 = xM/2; Stribeck friction set-valued at rest (stick while the needed force is "
        "within &plusmn;Fs); impacts v+ = -r v-; u = F(i_l, xM - x) - F(i_u, x) with "
        "0 &le; i &le; Imax.",
    ]
    return SectionOutput(paragraphs=text, tables=[Table(
        "table1_parameters", "Table I: the parameter set (SI units)",
        ["key", "value", "unit", "meaning"], rows)])


def compute_magnet(params: Params, settings: dict) -> SectionOutput:
    from ..magnet import force_law_from_params
    from ..plotting._style import MM, new_figure

    law = force_law_from_params(params)
    xM = params["plant.xM"]
    g = np.linspace(xM - params["plant.x_max"], params["plant.x_max"], 300)
    x = np.linspace(params["plant.x_min"], params["plant.x_max"], 300)
    fig, ax = new_figure(1, 2, width=11, height=4)
    for i in (4.0, 8.0, 12.0, 16.0, params["magnet.Imax"]):
        ax[0].plot(g * MM, law.force(i, g), label=f"i = {i:g} A")
    ax[0].set(xlabel="air gap g (mm)", ylabel="F (N)", yscale="log", title="force of one magnet")
    for imax in settings["imax"]:
        ax[1].plot(x * MM, law.force(imax, xM - x), label=f"upper bound, {imax:g} A")
        ax[1].plot(x * MM, -law.force(imax, x), "--", label=f"lower bound, {imax:g} A")
    ax[1].set(xlabel="x (mm)", ylabel="u (N)", ylim=(-100, 100),
              title="current-limited bounds of u (eq. 2)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    return SectionOutput(
        paragraphs=[f"Force law: <code>{params['magnet.law']}</code>. The bounds of the net "
                    "force move with the position: the far coil is weak."],
        figures=[Figure("magnet_force", "Magnet force against gap, and the bounds of u", fig)])


# -- key-on at the chosen gain (Fig. 19) --------------------------------------


def compute_keyon(params: Params, settings: dict) -> SectionOutput:
    from ..keyon import PAPER_EXPERIMENT, keyon

    r = keyon(params, params["control.K"])
    fig = r.plot()
    rows = [[k, v] for k, v in r.to_dict().items()
            if k not in ("spec_failures", "landing", "energy")]
    numbers = {"keyon_K": r.K, "keyon_x_k": r.x_k, "keyon_v_k": r.v_k, "keyon_t_k": r.t_k,
               "keyon_t_seat": r.t_seat, "keyon_spec_ok": r.spec_ok, "keyon_caught": r.caught}
    exp = PAPER_EXPERIMENT
    text = [f"Key-on with K = {r.K:g} N (control.K), Imax = {r.imax:g} A: "
            f"{'meets' if r.spec_ok else 'fails'} the specification; "
            f"t_k = {r.t_k * 1e3:.1f} ms, entry at x = {r.x_k * 1e3:.2f} mm, "
            f"v = {r.v_k:.3f} m/s; caught: {r.caught}, whole opening "
            f"{r.t_seat * 1e3:.1f} ms. The paper's bench at 22 N: x = {exp['x_k'] * 1e3:.2f} mm,"
            f" v = {exp['v_k']:.2f} m/s, {exp['t_open'] * 1e3:.1f} ms."]
    return SectionOutput(paragraphs=text, numbers=numbers,
                         figures=[Figure("fig19_keyon", "Fig. 19: the key-on manoeuvre", fig)],
                         tables=[Table("keyon", "Key-on result", ["quantity", "value"], rows)])


# -- landing and energy ------------------------------------------------------


def compute_landing(params: Params, settings: dict) -> SectionOutput:
    from ..digital import digital_keyon
    from ..keyon import keyon
    from ..landing import landing_trace
    from ..plotting.landing import plot_landing

    K = params["control.K"]
    runs = {}
    for kind in ("feedforward", "soft"):
        runs[("ideal", kind)] = keyon(params, K, landing=kind)
        runs[("bench", kind)] = digital_keyon(params, K, landing=kind)
    cols = [f"{chain}, {kind}" for chain, kind in runs]
    land_keys = ("v_contact", "rebounds", "max_rebound", "t_landing", "i_hold", "feasible",
                 "soft", "binding")
    energy_keys = ("keyon_J", "landing_J", "hold_W", "copper_J", "peak_current_A",
                   "peak_power_W", "total_J", "basis")
    rows = []
    for key in land_keys:
        rows.append([key] + [getattr(r.landing, key) if r.landing else None
                             for r in runs.values()])
    for key in energy_keys:
        rows.append([key] + [getattr(r.energy, key) if r.energy else None
                             for r in runs.values()])
    traces = [landing_trace(r) for r in runs.values() if r.reached]
    fig = plot_landing(traces)
    out = SectionOutput(
        figures=[Figure("landing_last_mm", "The last millimetre of each catch", fig)],
        tables=[Table("landing", f"Catch after the key-on at K = {K:g} N: feed-forward "
                      "against soft landing", ["quantity", *cols], rows)])
    ff, soft = runs[("ideal", "feedforward")], runs[("ideal", "soft")]
    bff, bsoft = runs[("bench", "feedforward")], runs[("bench", "soft")]

    def v(r):
        return r.landing.v_contact if r.landing else math.nan

    out.paragraphs.append(
        f"Ideal loop: the feed-forward catch lands at {v(ff):.3f} m/s, the soft landing at "
        f"{v(soft):.4f} m/s and holds with {soft.landing.i_hold if soft.landing else math.nan:.2f}"
        f" A instead of {params['control.catch_current']:g} A. Virtual bench: feed-forward "
        f"{v(bff):.3f} m/s, soft {v(bsoft):.3f} m/s"
        + (f" ({bsoft.landing.binding})" if bsoft.landing and bsoft.landing.binding else "")
        + ". Energies on the ideal loop are copper-loss estimates of the inverted currents; on "
        "the bench they are integrated from the coil states and switching voltages.")
    out.numbers.update({"landing_v_ideal_ff": v(ff), "landing_v_ideal_soft": v(soft),
                        "landing_v_bench_ff": v(bff), "landing_v_bench_soft": v(bsoft)})
    return out


# -- tuning (Table IV) -------------------------------------------------------


def compute_tuning(params: Params, settings: dict) -> SectionOutput:
    from ..tuning import tune

    res = tune(params, settings["imax"], dk=settings["dk"], tol=settings["tol"])
    rows = [[i.imax, i.k_min, i.k_max, i.limited_by] for i in res.intervals]
    numbers: dict = {"tune_common_lo": res.common[0] if res.common else None,
                     "tune_common_hi": res.common[1] if res.common else None}
    for i in res.intervals:
        numbers[f"tune_kmin_{i.imax:g}"] = i.k_min
        numbers[f"tune_kmax_{i.imax:g}"] = i.k_max
    common = ("none" if res.common is None
              else f"[{res.common[0]:.2f}, {res.common[1]:.2f}] N")
    return SectionOutput(
        paragraphs=[f"Admissible gains per current limit: the key-on meets the specification "
                    f"and the uncaught loop's steady impacts carry at most "
                    f"{res.limit.energy_fraction:.0%} of the stored energy "
                    f"({res.speed_limit:.2f} m/s). Common interval: {common}."],
        figures=[Figure("tuning", "Key-on time and impact speed against the gain", res.plot())],
        tables=[Table("table4_tuning", "Table IV: admissible gain intervals",
                      ["Imax (A)", "K_min (N)", "K_max (N)", "upper end set by"], rows)],
        numbers=numbers)


# -- robustness (Fig. 14) ----------------------------------------------------


def compute_robustness(params: Params, settings: dict) -> SectionOutput:
    from ..robustness import Distribution, friction_corners, monte_carlo

    K = params["control.K"]
    out = SectionOutput()
    for imax in settings["imax"]:
        c = friction_corners(params, K, imax=imax)
        out.figures.append(Figure(f"fig14_corners_{imax:g}A",
                                  f"Fig. 14: friction ±20 % corners, Imax = {imax:g} A",
                                  c.plot()))
        rows = [[r["case"], r["Fc"], r["Fs"], r["vs"], r["b"], r["t_k"], r["spec_ok"]]
                for r in c.rows()]
        out.tables.append(Table(f"corners_{imax:g}A", f"Friction corners at Imax = {imax:g} A",
                                ["case", "Fc", "Fs", "vs", "b", "t_k (s)", "spec"], rows))
        out.numbers[f"corners_ok_{imax:g}A"] = c.all_ok
        out.paragraphs.append(
            f"Imax = {imax:g} A, K = {K:g} N: {sum(x.result.spec_ok for x in c.cases)} of "
            f"{len(c.cases)} friction cases meet the specification; worst t_k "
            f"{max(x.result.t_k for x in c.cases) * 1e3:.1f} ms.")
    dists = [Distribution(k, "uniform", params[k] * 0.8, params[k] * 1.2)
             for k in ("friction.Fc", "friction.Fs", "friction.vs", "friction.b")]
    mc = monte_carlo(params, dists, np.arange(16.0, 26.01, 1.0), samples=settings["samples"],
                     seed=0)
    lo, hi = mc.band
    out.figures.append(Figure("montecarlo", "Monte Carlo: probability of meeting the spec",
                              mc.plot()))
    out.tables.append(Table("montecarlo", "Monte Carlo, friction uniform ±20 %",
                            ["K (N)", "P", "95 % low", "95 % high"],
                            [[k, p, a, b] for k, p, a, b in zip(mc.gains, mc.probability, lo,
                                                                hi, strict=True)]))
    out.numbers["mc_best_gain"] = mc.best_gain
    return out


# -- bifurcation (Figs. 7-13, Table III) ------------------------------------


def compute_bifurcation(params: Params, settings: dict) -> SectionOutput:
    from ..bifurcation import SweepOptions, bifurcation_analysis, phase_portraits
    from ..plotting.bifurcation import plot_phase_portraits

    imax_main = 18.0 if 18.0 in settings["imax"] else settings["imax"][-1]
    orbits_only = bifurcation_analysis(params, imax=[i for i in settings["imax"]
                                                     if i != imax_main])
    study = bifurcation_analysis(params, imax=[imax_main],
                                 sweep=SweepOptions(dk=settings["dk"]))
    main = study.diagram(imax_main)
    diagrams = sorted([*orbits_only.diagrams, main], key=lambda d: d.imax)
    out = SectionOutput()
    out.figures.append(Figure("fig7_bifurcation",
                              f"Fig. 7: closed-loop bifurcation diagram, Imax = {imax_main:g} A "
                              f"(sweeps at dk = {settings['dk']:g} N, exact cycles from the "
                              "return map)", main.plot()))
    portraits = phase_portraits(params.replace({"magnet.Imax": imax_main}),
                                settings["portrait_gains"], orbits=main.orbits)
    out.figures.append(Figure("figs8_13_portraits", "Figs. 8-13: phase portraits at "
                              + ", ".join(f"{k:g}" for k in settings["portrait_gains"]) + " N",
                              plot_phase_portraits(portraits)))
    lm = main.landmarks
    out.tables.append(Table(
        "landmarks", f"Landmarks at Imax = {imax_main:g} A, each bracketed",
        ["landmark", "K (N)", "low (N)", "high (N)", "method"],
        [[name, m.K, m.interval[0] if m.interval else None,
          m.interval[1] if m.interval else None, m.method] for name, m in lm.items()]))
    rows = []
    for d in diagrams:
        dl = d.landmarks
        rows.append([d.imax, dl["fold"].K, dl["hopf"].K, dl["grazing"].K,
                     dl["target_entry"].K,
                     "; ".join(f"{r.name} [{r.interval[0]:.3f}, {r.interval[1]:.3f})"
                               for r in d.regions)])
    out.tables.append(Table("table3_scenario", "Table III: the dynamic scenario for each Imax",
                            ["Imax (A)", "fold (N)", "Hopf (N)", "grazing III/IV (N)",
                             "target entry (N)", "regions"], rows))
    grazing = [r[3] for r in rows]
    # across Imax only the III/IV boundary may move, and it falls as Imax rises
    # (to within the 1e-5 N brackets of the located landmarks)
    same_rest = all(abs(r[1] - rows[0][1]) < 1e-4 and abs(r[2] - rows[0][2]) < 1e-4
                    for r in rows)
    falls = all(a > b for a, b in zip(grazing, grazing[1:], strict=False))
    names = [r.name for r in main.regions]
    starts = [r.interval[0] for r in main.regions]
    out.numbers.update({"fold": lm["fold"].K, "hopf": lm["hopf"].K,
                        "grazing": lm["grazing"].K, "target_entry": lm["target_entry"].K,
                        "iii_iv_moves": same_rest and falls,
                        "regions_in_order": names == ["I", "II", "III", "IV"]
                        and starts == sorted(starts)})
    sliding = lm.get("sliding")
    out.paragraphs.append(
        "Forward sweeps start from rest and continue the state from gain to gain; backward "
        "sweeps start near the closed position (x = 1 mm, v = 0). Cycles are fixed points of "
        "the return map on {v = 0, x > x0}, continued in K through the fold; the dashed green "
        "curves are the paper's describing-function estimate."
        + (f" The unstable cycle born at the fold ends on the equilibrium set at "
           f"K = {sliding.K:.4f} N (a sliding bifurcation); beyond it the separatrix is the "
           "edge of the equilibrium set." if sliding is not None else ""))
    return out


# -- the virtual bench (Figs. 15-19) ------------------------------------------


def compute_bench(params: Params, settings: dict) -> SectionOutput:
    from ..bifurcation import SweepOptions, bifurcation_analysis
    from ..digital import compare_diagrams, digital_keyon
    from ..keyon import keyon
    from ..plotting.digital import plot_diagram_comparison

    K = params["control.K"]
    ideal = keyon(params, K)
    bench = digital_keyon(params, K)
    out = SectionOutput()
    out.figures.append(Figure("fig19_bench_keyon",
                              f"Fig. 19 on the virtual bench: key-on at K = {K:g} N",
                              bench.plot()))
    keys = ("reached", "t_k", "x_k", "v_k", "spec_ok", "i_upper_max", "i_lower_max",
            "caught", "t_seat", "v_seat")
    out.tables.append(Table("bench_keyon", "Key-on: ideal loop against the virtual bench",
                            ["quantity", "ideal", "bench"],
                            [[k, getattr(ideal, k), getattr(bench, k)] for k in keys]))
    options = SweepOptions(dk=settings["dk"])
    ideal_study = bifurcation_analysis(params, sweep=options)
    cmp = compare_diagrams(params, ideal_study.table, ("forward", "backward"), options)
    fig = plot_diagram_comparison(ideal_study.table, cmp)
    out.figures.append(Figure("fig15_bench_diagram", "Fig. 15: ideal and bench diagrams", fig))
    out.tables.append(Table("bench_landmarks", "Landmark shifts, bench against ideal "
                            "(brute force, same grid)", ["landmark", "ideal (N)", "bench (N)",
                                                         "shift (N)"],
                            [[s["name"], s["ideal"], s["digital"],
                              s["shift"]] for s in cmp.shifts]))
    out.paragraphs.append(
        f"The bench samples every {bench.sample_period * 1e6:.0f} us, measures the position "
        f"with a 37 kHz laser sensor, estimates the velocity with a derivative filter (dead "
        f"zone eps = {bench.eps:.4f} m/s from its noise) and drives each coil with a "
        f"hysteresis current loop from 12 V. Key-on at {K:g} N: ideal t_k = "
        f"{ideal.t_k * 1e3:.1f} ms, bench {bench.t_k * 1e3:.1f} ms; whole opening "
        f"{ideal.t_seat * 1e3:.1f} ms against {bench.t_seat * 1e3:.1f} ms (paper's bench: "
        "70.2 ms).")
    out.numbers.update({"bench_t_k": bench.t_k, "bench_t_seat": bench.t_seat,
                        "bench_x_k": bench.x_k, "bench_v_k": bench.v_k})
    return out


# -- validation and sensitivity (Figs. 2-4) -----------------------------------


def compute_validation(params: Params, settings: dict) -> SectionOutput:
    from ..identification import FitOptions, GAOptions, identify, synth_free
    from ..sensitivity import FRICTION_NAMES, sensitivity_analysis

    out = SectionOutput()
    # a bench-like record from a valve whose friction differs from the base set
    truth = params.replace({k: params[k] * f for k, f in settings["truth"].items()})
    record = synth_free(truth, seed=1)
    ga = GAOptions(**settings["ga"])
    fit = identify(record, params, ("Fc", "Fs", "vs", "b"),
                   options=FitOptions(ga=ga, profile_points=settings["profile"]),
                   seed=1)
    out.figures.append(Figure("fig2_identification", "Fig. 2: synthetic bench record (5 um "
                              "noise, 50 kHz) against the identified model", fit.plot()))
    rows = []
    for name, fp in fit.fitted.items():
        true = truth[f"friction.{name}"]
        rows.append([name, true, fp.value, fp.stderr, 100 * (fp.value / true - 1),
                     "yes" if fp.determined else "no"])
    out.tables.append(Table("identification", "Identified friction parameters (the record "
                            "was made from the 'true' values)",
                            ["parameter", "true", "fitted", "std. error", "error (%)",
                             "determined by the data"], rows))
    out.paragraphs.append(
        f"Genetic algorithm then Levenberg-Marquardt on J = integral of the squared position "
        f"error; {fit.model_runs} model runs. "
        + " ".join(html.escape(w) for w in fit.warnings))
    sens = sensitivity_analysis(params, range_=0.2, steps=settings["steps"])
    out.figures.append(Figure("fig3_fig4_sensitivity", "Figs. 3-4: sensitivity index (6) of "
                              "the free response, one parameter at a time and all friction "
                              "parameters together", sens.plot()))
    out.tables.append(Table("sensitivity", "Index (6) in %, one parameter at a time",
                            ["parameter", *[f"{100 * d:+.0f} %" for d in sens.deltas]],
                            [[n.split(".")[1], *sens.index[n].tolist()] for n in sens.ranking]))
    within = np.abs(sens.deltas) <= 0.1 + 1e-12
    friction_10 = max(float(np.max(sens.index[n][within])) for n in FRICTION_NAMES)
    together = float(np.max(sens.together.index)) if sens.together is not None else None
    mk_10 = max(float(np.max(sens.index[n][within])) for n in ("plant.m", "plant.k"))
    out.numbers.update({"sens_one_10": friction_10, "sens_all": together})
    out.paragraphs.append(
        f"Ranking: {', '.join(n.split('.')[1] for n in sens.ranking)}. The friction "
        f"parameters move the free response by at most {friction_10:.2f} % at ±10 % "
        f"(the paper: under 3 %) and {together:.2f} % all together at ±20 % (the paper: under "
        f"6 %); the mass and the stiffness, which set the frequency, reach {mk_10:.1f} % at "
        "±10 %: the index accumulates the phase drift.")
    return out


# -- comparison with the paper ----------------------------------------------

_PAPER_ROWS = [
    # (label, paper text, number key, paper value, check, tolerance text)
    ("static friction Fs (N)", "13.9", "Fs", 13.9, "abs:0.05", "± 0.05"),
    ("fold of cycles (N)", "4.4 - 4.8", "fold", 4.6, "range:4.4:4.8", "in (4.4, 4.8)"),
    ("subcritical Hopf (N)", "13.9", "hopf", 13.9, "abs:0.05", "± 0.05"),
    ("grazing (N)", "19.45", "grazing", 19.45, "abs:0.25", "± 0.25"),
    ("least K entering Omega_o (N)", "16.25", "target_entry", 16.25, "abs:0.25", "± 0.25"),
    ("t_k <= 100 ms needs K >= (N)", "17.6", "tune_kmin_18", 17.6, "abs:0.4", "± 0.4"),
    ("common gain range low end (N)", "<= 19", "tune_common_lo", 19.0, "max:19", "<= 19"),
    ("common gain range high end (N)", ">= 22", "tune_common_hi", 22.0, "min:22", ">= 22"),
    ("regions I-IV in this order along K", "yes", "regions_in_order", True, "true", "true"),
    ("other Imax: only the III/IV boundary moves, lower for larger Imax", "yes",
     "iii_iv_moves", True, "true", "true"),
    ("friction ±20 %: spec still met (18 A)", "yes", "corners_ok_18A", True, "true", "true"),
    ("sensitivity, one parameter ±10 % (%)", "< 3", "sens_one_10", 3.0, "max:3", "< 3"),
    ("sensitivity, all together (%)", "< 6", "sens_all", 6.0, "max:6", "< 6"),
    ("bench K = 22: entry x (mm)", "6.17", "keyon_x_k_mm", 6.17, "compare", "comparison"),
    ("bench K = 22: entry v (m/s)", "0.07", "keyon_v_k", 0.07, "compare", "comparison"),
    ("bench K = 22: whole opening (ms)", "70.2", "keyon_t_seat_ms", 70.2, "compare",
     "comparison"),
    ("virtual bench K = 22: entry x (mm)", "6.17", "bench_x_k_mm", 6.17, "compare",
     "comparison"),
    ("virtual bench K = 22: entry v (m/s)", "0.07", "bench_v_k", 0.07, "compare",
     "comparison"),
    ("virtual bench K = 22: whole opening (ms)", "70.2", "bench_t_seat_ms", 70.2, "compare",
     "comparison"),
]


def _check(rule: str, value, paper) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "missing"
    if rule == "compare":
        return "comparison"
    kind, *arg = rule.split(":")
    if kind == "true":
        ok = bool(value)
    elif kind == "abs":
        ok = abs(float(value) - float(paper)) <= float(arg[0])
    elif kind == "range":
        ok = float(arg[0]) < float(value) < float(arg[1])
    elif kind == "max":
        ok = float(value) <= float(arg[0])
    else:
        ok = float(value) >= float(arg[0])
    return "pass" if ok else "FAIL"


def comparison_table(numbers: dict, params: Params, is_preset: bool) -> Table:
    numbers = dict(numbers)
    numbers["Fs"] = params["friction.Fs"]
    for key in ("keyon_x_k", "keyon_t_seat", "bench_x_k", "bench_t_seat"):
        if numbers.get(key) is not None:
            numbers[f"{key}_{'mm' if key.endswith('x_k') else 'ms'}"] = numbers[key] * 1e3
    rows = []
    for label, paper_text, key, paper, rule, tol in _PAPER_ROWS:
        value = numbers.get(key)
        if isinstance(value, float):
            shown = round(value, 4)
            # a difference only where the paper gives a value, not a bound
            diff = (round(value - paper, 4)
                    if rule.startswith(("abs", "compare")) and isinstance(paper, float) else "")
        else:
            shown, diff = value, ""
        if is_preset:
            rows.append([label, paper_text, shown, diff, tol, _check(rule, value, paper)])
        else:
            rows.append([label, shown])
    columns = (["quantity", "paper", "emva", "difference", "tolerance", "verdict"]
               if is_preset else ["quantity", "this valve"])
    return Table("paper_comparison", "Every number the paper reports, against this model",
                 columns, rows)


# -- key-on strategies compared --------------------------------------------------


def compute_strategies(params: Params, settings: dict) -> SectionOutput:
    from ..strategies.compare import compare_strategies

    r = compare_strategies(params, samples=settings["samples"],
                           detuning_samples=settings["detuning_samples"], seed=0)
    d = r.to_dict()
    v = d["verdict"]

    def ms(t):
        return "no entry" if t is None else f"{t * 1e3:.1f}"

    rows = [[x["strategy"], x["setting"], f"{x['success']:.1%}", ms(x["t_k_median"]),
             ms(x["t_k_p95"]), ms(x["ideal"]["t_k"]), ms(x["bench"]["t_k"]), x["energy"],
             x["peak_current"], x["ideal"]["strokes"]] for x in d["rows"]]
    band = v["resonance_entry_ratios"]
    f_lo, f_hi = v["frequency_spread"]
    causes = v["success_by_cause"]

    def said(flag) -> str:
        return "not measured" if flag is None else ("holds" if flag else "does not hold")

    by_cause = "; ".join(
        f"{'friction alone' if c == 'friction' else 'k and m alone'}: resonance "
        f"{s['resonance']:.1%}, paper's law {s['paper']:.1%}" for c, s in causes.items())
    text = [
        f"The paper's claim (Section I): {html.escape(v['claim'])}.",
        f"Measured, {d['samples']} Monte Carlo samples per strategy (friction "
        f"&plusmn;{params['strategies.mc_friction']:.0%}, k &plusmn;"
        f"{params['strategies.mc_stiffness']:.0%}, m &plusmn;{params['strategies.mc_mass']:.0%}"
        f", the same draws for every strategy, resonance tuned on the nominal "
        f"f_n = {d['natural_frequency']:.1f} Hz): the spec is met by {v['paper_success']:.1%} "
        f"(paper's law), {v['energy_success']:.1%} (energy law), "
        f"{v['resonance_success']:.1%} (resonance) and {v['bound_success']:.1%} (bound).",
        f"On the nominal valve the resonance excitation enters only for f_drive/f_n in "
        f"{'no point' if band is None else f'[{band[0]:g}, {band[1]:g}]'}, while the "
        f"k and m draws move f_n over [{f_lo:.3f}, {f_hi:.3f}] of its nominal value. "
        f"{by_cause}.",
        f"<b>Verdict</b>: 'requires good knowledge of the resonance frequency' "
        f"{said(v['frequency_claim_holds'])}; 'suffers mainly from friction variations' "
        f"{said(v['friction_claim_holds'])}: an open-loop square wave keeps its phase under "
        "Coulomb friction (a constant force only shifts the centre of each half turn), and "
        "loses it when k or m move the natural frequency.",
        f"The current-limit bound (u at the coil bound in the direction of v until the "
        f"energy suffices, then held) is the fastest on the ideal loop: "
        f"{d['bound_is_fastest']}. It is not a lower bound for every valve: where the "
        "bound's first stroke stalls short of the stop (on the preset between about 16 and "
        "17.5 A) the resonance excitation enters sooner, and on the bench the slew of the "
        "coils makes it stall at 18 A too (docs/strategies.md). Energy: "
        f"{d['energy_kind']}, on the virtual bench.",
    ]
    if settings.get("bench_samples"):
        from ..strategies.compare import default_strategies, strategy_monte_carlo

        bmc = strategy_monte_carlo(params, default_strategies(params),
                                   samples=settings["bench_samples"], seed=0,
                                   bench=True)
        text.append(
            f"The same draws on the virtual bench ({bmc.samples} samples): " + ", ".join(
                f"{n} {x:.1%}" for n, x in zip(bmc.strategies, bmc.success(), strict=True))
            + " meet the specification: the chain's lag slows the closed loops, not the "
            "open-loop wave.")
    out = SectionOutput(paragraphs=text)
    res_band = "no entry" if band is None else f"[{band[0]:g}, {band[1]:g}]"
    fr = causes.get("friction", {})
    out.tables.append(Table(
        "strategies_claim", "The paper's claim beside the measured answer",
        ["the paper says", "measured", "verdict"],
        [["resonance excitation requires good knowledge of the resonance frequency",
          f"enters for f_drive/f_n in {res_band}; f_n spread of the draws "
          f"[{f_lo:.3f}, {f_hi:.3f}]; success {v['resonance_success']:.1%} against "
          f"{v['paper_success']:.1%} for the paper's law", said(v["frequency_claim_holds"])],
         ["it suffers from parameter uncertainties mainly due to friction variations",
          "friction alone: " + (", ".join(f"{k} {x:.1%}" for k, x in fr.items()) or "-"),
          said(v["friction_claim_holds"])],
         ["the energy-based law does not",
          f"paper's law {v['paper_success']:.1%}, energy law {v['energy_success']:.1%}",
          said(v["paper_success"] >= v["resonance_success"])]]))
    out.tables.append(Table(
        "strategies", "Key-on strategies compared (t_k quantiles over all samples, no entry "
        "counting as infinite; energy and peak current on the bench)",
        ["strategy", "setting", "success", "t_k median (ms)", "t_k p95 (ms)",
         "ideal t_k (ms)", "bench t_k (ms)", "energy (J)", "peak current (A)", "strokes"],
        rows))
    out.tables.append(Table(
        "strategies_detuning", "Resonance excitation against f_drive / f_n",
        ["f_drive / f_n", "nominal t_k (ms)", "success", "t_k median (ms)"],
        [[x["ratio"], ms(x["nominal_t_k"]), x["success"], ms(x["t_k_median"])]
         for x in d["detuning"]["rows"]]))
    out.figures.append(Figure("strategies", "Key-on strategies: Monte Carlo, detuning, "
                              "time-energy front", r.plot()))
    out.numbers.update({"strategies_bound_fastest": d["bound_is_fastest"],
                        "strategies_resonance_success": v["resonance_success"],
                        "strategies_paper_success": v["paper_success"],
                        "strategies_frequency_claim": v["frequency_claim_holds"],
                        "strategies_friction_claim": v["friction_claim_holds"]})
    return out


def _quick_full(quick_value, full_value):
    return lambda quick: quick_value if quick else full_value


SECTIONS: list[Section] = [
    Section("model", "The model and its parameters (Table I)",
            ("meta", "plant", "friction", "impact", "magnet", "control", "target", "coil",
             "sensor"),
            compute_model, _quick_full({}, {})),
    Section("magnet", "Magnet force law and current-limited bounds", ("plant", "magnet"),
            compute_magnet, _quick_full({"imax": [12.0, 18.0]}, {"imax": [12.0, 18.0]})),
    # the free response is simulated with the whole plant: magnet and target are read too
    Section("validation", "Identification, validation and sensitivity (Figs. 2-4)",
            ("plant", "friction", "impact", "magnet", "target"), compute_validation,
            _quick_full({"truth": {"friction.Fc": 1.15, "friction.b": 0.85}, "steps": 5,
                         "ga": {"population": 16, "generations": 8, "parents": 6},
                         "profile": 0},
                        {"truth": {"friction.Fc": 1.15, "friction.b": 0.85}, "steps": 9,
                         "ga": {"population": 32, "generations": 25, "parents": 10},
                         "profile": 9})),
    Section("tuning", "Tuning the gain (Table IV)",
            ("plant", "friction", "impact", "magnet", "control", "target"), compute_tuning,
            _quick_full({"imax": [12.0, 14.0, 16.0, 18.0], "dk": 1.0, "tol": 0.05},
                        {"imax": [12.0, 14.0, 16.0, 18.0, 20.0], "dk": 0.5, "tol": 0.01})),
    Section("robustness", "Robustness to friction (Fig. 14)",
            ("plant", "friction", "impact", "magnet", "control", "target"), compute_robustness,
            _quick_full({"imax": [18.0, 12.0], "samples": 100},
                        {"imax": [18.0, 12.0], "samples": 1000})),
    Section("bifurcation", "Bifurcation analysis against the gain (Figs. 7-13, Table III)",
            ("plant", "friction", "impact", "magnet", "control", "target"), compute_bifurcation,
            _quick_full({"imax": [12.0, 14.0, 16.0, 18.0], "dk": 0.25,
                         "portrait_gains": [4.4, 4.8, 14.0, 19.45, 30.0]},
                        {"imax": [12.0, 14.0, 16.0, 18.0], "dk": 0.05,
                         "portrait_gains": [4.4, 4.8, 14.0, 19.45, 30.0]})),
    Section("atlas", "Design atlas: every landmark in the friction scale",
            ("plant", "friction", "impact", "magnet", "control", "target"), compute_atlas,
            _quick_full({"range": [0.6, 1.4], "steps": 8, "tol": 1e-3, "map": None},
                        {"range": [0.6, 1.4], "steps": 12, "tol": 1e-4, "map": [16, 9]})),
    Section("bench", "The virtual test bench against the ideal model (Figs. 15-19)",
            ("plant", "friction", "impact", "magnet", "control", "target", "coil", "sensor"),
            compute_bench, _quick_full({"dk": 1.0}, {"dk": 0.25})),
    Section("strategies", "Key-on strategies compared",
            ("plant", "friction", "impact", "magnet", "control", "target", "coil", "sensor",
             "strategies"), compute_strategies,
            _quick_full({"samples": 100, "detuning_samples": 40, "bench_samples": 0},
                        {"samples": 1000, "detuning_samples": 200, "bench_samples": 200})),
    Section("keyon", "The key-on manoeuvre at the chosen gain (Fig. 19)",
            ("plant", "friction", "impact", "magnet", "control", "target"), compute_keyon,
            _quick_full({}, {})),
    Section("landing", "Landing and energy",
            ("plant", "friction", "impact", "magnet", "control", "target", "coil", "sensor",
             "landing"), compute_landing, _quick_full({}, {})),
]
