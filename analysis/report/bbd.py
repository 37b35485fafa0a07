"""Section 3: the Box-Behnken design, ANOVA and the equation in actual units (the paper's Tables 6-8, Eq. 5)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.contract import PAPER
from analysis.report.files import figures_md, run_table
from analysis.report.markdown import md_table, stage_not_run

__all__ = ["equation", "bbd_section"]


def _anova_table(model: dict) -> pd.DataFrame:
    summ = model["anova_summary"]
    sources = [("Model", summ["model"]), *model["anova"].items(), ("Residual", summ["residual"]),
               ("Lack of fit", summ["lack_of_fit"]), ("Pure error", summ["pure_error"]), ("Total", summ["total"])]
    return pd.DataFrame([{"source": name, "sum of squares": a["sum_sq"], "df": a["df"],
                          "mean square": a["sum_sq"] / a["df"] if a["df"] else None,
                          "F": a.get("F"), "p": a.get("p_value")} for name, a in sources])


def equation(model: dict, names: dict[str, str]) -> str:
    """The model in actual units, e.g. ``θ = 17.9 − 14.0·D + ...``, and what each symbol is."""
    terms = []
    for term, coef in model["coef_actual"].items():
        if term == "Intercept":
            terms.append(f"{coef:.4g}")
            continue
        sym = term.replace(":", "·").replace("^2", "²")
        terms.append(f"{'−' if coef < 0 else '+'} {abs(coef):.4g}·{sym}")
    where = ", ".join(f"{s} = {n}" for s, n in names.items())
    return f"θ = {' '.join(terms)}  ({where})"


def bbd_section(s: dict, results: Path) -> list[str]:
    resp, r = s["responses"], s["analysis"]
    if resp is None or r is None:
        return [stage_not_run("bbd", results)]
    names = r["parameters"]
    lines = ["Design and responses (analogue of Table 6; actual values):", "",
             md_table(run_table(resp, ["run_id", *r["factors"], *names.values()])), ""]
    for key, table in (("full", "Table 7"), ("reduced", "Table 8")):
        m = r[key]
        fit = (f"R² {m['r2']:.4f}, adjusted R² {m['r2_adj']:.4f}, predicted R² {m['r2_pred']:.4f}, "
               f"std. dev. {m['std_dev']:.4g}°, CV {m['cv_pct']:.3g} %, adequate precision {m['adeq_precision']:.4g}, "
               f"lack-of-fit p {m['lack_of_fit_p']:.3g}")
        lines += [f"ANOVA of the {key} quadratic model (analogue of {table}; Type III, coded units): {fit}.", "",
                  md_table(_anova_table(m)), "", f"Equation, actual units: {equation(m, names)}", ""]
    pf = PAPER["reduced_fit"]
    lines += [f"Paper's reduced model (Table 8, Eq. 5): terms {', '.join(PAPER['reduced_terms'])}; R² {pf['r2']}, "
              f"adjusted {pf['r2_adj']}, predicted {pf['r2_pred']}, CV {pf['cv_pct']} %, adequate precision "
              f"{pf['adeq_precision']}, lack-of-fit p {pf['lack_of_fit_p']}; {PAPER['equation']}.", ""]
    return lines + figures_md(s, results)
