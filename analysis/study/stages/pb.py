"""Stage 1: Plackett–Burman screening (the paper's Tables 3 and 4).

``python -m analysis stage pb [--results DIR] [run options] [--significant E,F,G]``

Runs the PB design (default: the 8 factors of ``factors.csv`` and the dummies J, K, L in
12 runs, plus 1 centre point — the committed ``doe_tables/pb.csv``), screens the angle
(``analysis/stats/screening.py``: effects, dummy-column error, curvature) and decides which
factors go on: those significant at ``--screen-alpha`` in the t-test with the dummy/pure error;
if fewer than 3 are, the next ones by |effect| until 3 (a Box–Behnken design needs 3),
saying so. ``--significant`` replaces that decision.

Writes ``<results>/pb/``: ``design.csv``, runs, ``responses.csv``, ``screening.json``,
``effects.csv`` (Table 4's columns), ``decisions.json``, ``stage.json``,
``figures/pareto.png``.
"""
from __future__ import annotations

from analysis import contract, figures
from analysis.contract import RESPONSE
from analysis.errors import InputError
from analysis.layout import DECISIONS_JSON, FIGURES, STAGE_ANALYSIS
from analysis.stats import screening
from analysis.stats.designs import plackett_burman
from analysis.study.config import PbConfig
from analysis.study.stages.common import announce, decision, run_stage_design, stage_dir, write_json, write_text


MIN_FACTORS = 3  # a Box-Behnken design needs at least 3 factors


def choose_significant(result: dict, override: list[str] | None, factors: list[str]) -> dict:
    """The decision on the factors that go on, with its reason.

    Parameters
    ----------
    result
        :func:`analysis.stats.screening.screen` result.
    override
        The configuration's ``significant`` (``None``: decide automatically).
    factors
        The screened factors.

    Returns
    -------
    dict
        A decision record (:func:`analysis.study.stages.common.decision`); ``value`` sorted
        by symbol.
    """
    eff = result["effects"]
    flag = "--significant SYMBOLS (e.g. E,F,G)"
    if override is not None:
        unknown = [s for s in override if s not in factors]
        if unknown:
            raise InputError(f"`significant`: {', '.join(unknown)} not among the screened factors "
                             f"({', '.join(factors)})")
        if len(override) < MIN_FACTORS:
            raise InputError(f"`significant`: a Box-Behnken design needs at least {MIN_FACTORS} factors")
        return decision(sorted(override), "given on the command line", flag, automatic=False)

    def p(s: str) -> str:
        return f"{s} (effect {eff[s]['effect']:+.3g}, p = {eff[s]['p_value']:.3g})"

    chosen = list(result["significant"])
    reason = (f"{result['significance_basis']} at alpha = {result['alpha']:g}: "
              + (", ".join(p(s) for s in chosen) if chosen else "none significant"))
    if len(chosen) < MIN_FACTORS:
        by_rank = sorted(eff, key=lambda s: eff[s]["rank"])
        added = [s for s in by_rank if s not in chosen][: MIN_FACTORS - len(chosen)]
        chosen += added
        reason += (f"; added the next by |effect|: {', '.join(p(s) for s in added)}, "
                   f"because a Box-Behnken design needs at least {MIN_FACTORS} factors")
    return decision(sorted(chosen), reason, flag, automatic=True)


def main(config: PbConfig) -> int:
    """Run and screen the PB design; decide the significant factors."""
    factors = contract.factors()
    symbols = list(config.factors) if config.factors else list(factors.index)  # none given: all
    dummies = list(config.dummies)
    override = list(config.significant) if config.significant else None  # none given: decided here
    table = plackett_burman(factors, symbols, dummies, config.centre, config.base_seed, config.matrix)
    responses = run_stage_design("pb", table, config)
    result = screening.screen(responses, RESPONSE, symbols, dummies, config.screen_alpha)
    folder = stage_dir(config.results, "pb")
    write_json(folder / STAGE_ANALYSIS["pb"], result)
    effects = screening.effects_table(result)
    effects.insert(1, "parameter", [factors.at[s, "name"] for s in effects["symbol"]])
    write_text(folder / "effects.csv", effects.to_csv(index=False, float_format="%.6g"))
    figures.pareto(result, folder / FIGURES / "pareto.png")
    chosen = choose_significant(result, override, symbols)
    announce("pb", "significant factors", chosen)
    write_json(folder / DECISIONS_JSON, {"significant": chosen})
    return 0
