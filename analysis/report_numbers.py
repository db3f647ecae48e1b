"""The numbers of a study's analysis report: one function per report section, all JSON-serialisable.

Input is the long table of outcomes per participant x trial (plus, optionally, the passed encounters
and subsampled positions); :func:`build_report` runs the seed paper's analyses on it:

* per between-subjects level (or for everyone): ``outcome ~ algorithm + order + (1 | participant)``
  by REML for every outcome, EMMs per algorithm (equal weights over order positions) with
  Satterthwaite df and 95 % CIs, all pairwise differences with BH-adjusted p-values, and letters;
* with a between-subjects factor: the ML likelihood-ratio test of algorithm x factor on the algorithms
  present at every level, Welch t-tests as manipulation checks, residual variance per level
  (heteroskedastic vs homoskedastic model by AIC and LRT), and walking speed as a continuous
  moderator with planned NL - SM contrasts at its 25th/50th/75th percentiles;
* the passing-side convention per algorithm (binomial tests against 50 %);
* the figures: EMMs with significance bars, trajectory density maps, NL - SM differences against speed.

The HTML page is rendered from these numbers by :mod:`analysis.report` (a Jinja template).
"""

from __future__ import annotations

import datetime as _dt
import math
import platform
import re
import warnings
from dataclasses import dataclass, field
from importlib import metadata

import numpy as np
import pandas as pd
from scipy import stats

from analysis.anova import anova
from analysis.between import (
    compare_residual_variance,
    interaction_test,
    moderator_contrasts,
    paired_differences,
    shared_levels,
    welch_test,
)
from analysis.catalogue import crt_column, d0_column
from analysis.comparisons import pairwise
from analysis.conventions import convention_tests
from analysis.design import InsufficientDataError
from analysis.diagnostics import participant_influence, residual_summary, residual_table
from analysis.effect_sizes import effect_sizes, variance_explained
from analysis.emm import emmeans
from analysis.glmm import fit_binomial_glmm, glmm_probabilities
from analysis.letters import LETTER_CONVENTIONS, letters_table
from analysis.mixed import FitWarning, fit_mixed, fixed_effects, model_formula, variance_components
from analysis.params import D0_SENSITIVITY, DC_SENSITIVITY
from analysis.sensitivity import crt_sensitivity, responsibility_sensitivity

__all__ = [
    "CHECKS",
    "GLMM_AGQ",
    "LETTER_CONVENTIONS",
    "OUTCOMES",
    "REPORT_SCHEMA",
    "TRIAL_ID_COLUMNS",
    "Outcome",
    "StudyReport",
    "between_section",
    "build_report",
    "conventions_glmm_section",
    "conventions_section",
    "data_summary_section",
    "density_section",
    "sensitivity_section",
    "methods_section",
    "moderator_section",
    "settings_section",
    "study_section",
    "within_section",
]

REPORT_SCHEMA = 1
#: Identifying columns every trials table must have.
TRIAL_ID_COLUMNS = ("participant", "condition", "position", "between_level")


@dataclass(frozen=True)
class Outcome:
    """One analysed outcome: its column in the trials table, label, unit and kind."""

    column: str
    label: str
    unit: str = ""
    kind: str = "questionnaire"


def measure_outcomes(registry=None) -> tuple[Outcome, ...]:
    """The trajectory outcomes: every entry of the measures registry with an ``outcome`` label."""
    from analysis.catalogue import MEASURES

    return tuple(
        Outcome(m.name, m.outcome, m.unit, "trajectory") for m in (registry or MEASURES).outcome_measures()
    )


#: The questionnaire scales the seed paper analyses (a study's own come from its instrument definitions).
QUESTIONNAIRE_OUTCOMES = (
    Outcome("competence", "RoSAS Competence", "1-9"),
    Outcome("discomfort", "RoSAS Discomfort", "1-9"),
    Outcome("tlx_mental", "NASA-TLX Mental demand", "1-21"),
    Outcome("tlx_physical", "NASA-TLX Physical demand", "1-21"),
    Outcome("tlx_temporal", "NASA-TLX Temporal demand", "1-21"),
    Outcome("tlx_performance", "NASA-TLX Performance", "1-21"),
    Outcome("tlx_effort", "NASA-TLX Effort", "1-21"),
    Outcome("tlx_frustration", "NASA-TLX Frustration", "1-21"),
    Outcome("l1", "L1: the robot will bump into me", "1-7"),
    Outcome("l2", "L2: I could tell where the robot wants to go", "1-7"),
)
#: The outcomes the seed paper analyses, in report order.
OUTCOMES = QUESTIONNAIRE_OUTCOMES + measure_outcomes()

#: Manipulation checks between levels of the between-subjects factor (Welch t-tests).
CHECKS = (
    Outcome("tlx_mental", "NASA-TLX Mental demand", "1-21"),
    Outcome("human_mean_speed_m_s", "Human walking speed", "m/s", "trajectory"),
    Outcome("robot_aa_m_s2", "Robot average acceleration", "m/s^2", "trajectory"),
)


@dataclass
class StudyReport:
    """Result of :func:`build_report`: ``data`` is JSON-serialisable, ``figures`` maps names to Figures."""

    data: dict
    figures: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------- helpers


def _clean(value):
    """JSON-safe: NaN/inf -> None, numpy scalars -> Python."""
    kind = type(value)
    if kind is str or kind is int or value is None:
        return value
    if kind is float:
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_clean(v) for v in value.tolist()]
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def _records(frame: pd.DataFrame) -> list[dict]:
    columns = [str(c) for c in frame.columns]
    return [
        {c: _clean(v) for c, v in zip(columns, row, strict=True)}
        for row in zip(*(frame[c].tolist() for c in frame.columns), strict=True)
    ]


def _software() -> dict:
    versions = {"python": platform.python_version()}
    for name in ("hallway-study", "numpy", "scipy", "pandas", "statsmodels", "matplotlib"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_").lower() or "all"


def _fit_summary(fit) -> dict:
    return {
        "formula": model_formula(fit),
        "n_obs": fit.n_obs,
        "n_groups": fit.n_groups,
        "loglik": fit.loglik,
        "aic": fit.aic,
        "bic": fit.bic,
        "fixed_effects": _records(fixed_effects(fit)),
        "variance_components": _records(variance_components(fit)),
        "notes": list(fit.notes),
    }


_DATA_ERRORS = (InsufficientDataError, np.linalg.LinAlgError)


# ---------------------------------------------------------------------------------------------- analyses


@dataclass(frozen=True)
class _Options:
    """How the within-subjects numbers are computed (build_report's ``df``, ``adjust`` and ``letters``)."""

    alpha: float = 0.05
    df: str = "satterthwaite"
    adjust: str = "bh"
    letters: str = "paper"


class _Warnings:
    """Collects the FitWarnings raised by every fit inside a block (also fits made by other modules);
    other warnings pass through."""

    def __enter__(self):
        self._ctx = warnings.catch_warnings(record=True)
        self.caught = self._ctx.__enter__()
        warnings.simplefilter("always", FitWarning)
        return self

    @property
    def messages(self) -> list[str]:
        return list(dict.fromkeys(str(w.message) for w in self.caught if issubclass(w.category, FitWarning)))

    def __exit__(self, *exc):
        caught = list(self.caught)
        self._ctx.__exit__(*exc)
        self.caught = caught
        for w in caught:
            if not issubclass(w.category, FitWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return False


def _within(frame: pd.DataFrame, outcome: Outcome, levels: dict, opts: _Options) -> tuple[dict, tuple | None]:
    formula = f"{outcome.column} ~ algorithm + order"
    with _Warnings() as caught:
        try:
            fit = fit_mixed(frame, formula, group="participant", levels=levels)
            if fit.n_obs <= fit.n_params:  # effect sizes (and a reader) need residual degrees of freedom
                raise InsufficientDataError(
                    f"{outcome.column}: {fit.n_obs} observations of {fit.n_groups} participants for {fit.n_params} "
                    "model parameters; no residual degrees of freedom left"
                )
            emm = emmeans(fit, "algorithm", df=opts.df)
            pairs = pairwise(fit, "algorithm", adjust=opts.adjust, df=opts.df)
        except _DATA_ERRORS as error:
            return {"label": outcome.label, "unit": outcome.unit, "error": str(error)}, None
    letters = letters_table(emm, pairs, alpha=opts.alpha, convention=opts.letters)
    residuals = residual_table(fit, "algorithm")
    influence = participant_influence(fit)
    diagnostics = residual_summary(fit, "algorithm", residuals=residuals, influence=influence)
    eff = effect_sizes(fit, "algorithm", df=opts.df)
    result = {
        "label": outcome.label,
        "unit": outcome.unit,
        "model": _fit_summary(fit),
        "emmeans": _records(emm),
        "pairwise": _records(pairs),
        "letters": dict(zip(letters["level"], letters["letters"], strict=True)),
        "anova": {
            "satterthwaite": _records(anova(fit, ddf="satterthwaite")),
            "kenward_roger": _records(anova(fit, ddf="kenward-roger")),
        },
        "effect_sizes": {
            "sigma": float(np.sqrt(fit.theta[1])),
            "edf": fit.n_obs - fit.n_params,
            "table": _records(eff),
        },
        "variance_explained": _clean(variance_explained(fit)),
        "diagnostics": _clean(diagnostics),
        "warnings": caught.messages,
    }
    return result, (emm, pairs, residuals, influence)


def _between(frame: pd.DataFrame, factor: str, outcomes, levels: dict, conditions: list[str]) -> dict:
    shared = shared_levels(frame, "algorithm", factor)
    out: dict = {
        "factor": factor,
        "levels": levels[factor],
        "shared_algorithms": shared,
        "interaction": {},
        "manipulation_checks": {},
        "residual_variance": {},
    }
    sub = frame[frame["algorithm"].astype(str).isin(shared)]
    for outcome in outcomes:
        with _Warnings() as caught:
            try:
                row = interaction_test(frame, outcome.column, within="algorithm", between=factor, levels=levels)
                out["interaction"][outcome.column] = {"label": outcome.label, **_records(row)[0]}
            except _DATA_ERRORS as error:
                out["interaction"][outcome.column] = {"label": outcome.label, "error": str(error)}
        out["interaction"][outcome.column]["warnings"] = caught.messages
        with _Warnings() as caught:
            try:
                vc = compare_residual_variance(
                    sub, f"{outcome.column} ~ algorithm * {factor} + order", by=factor, levels=levels
                )
                out["residual_variance"][outcome.column] = {
                    "label": outcome.label,
                    "formula": model_formula(vc.heteroskedastic),
                    "models": _records(vc.models),
                    "by_level": _records(vc.residual_variance),
                    "delta_aic": float(vc.models["aic"].iloc[1] - vc.models["aic"].iloc[0]),
                }
            except _DATA_ERRORS as error:
                out["residual_variance"][outcome.column] = {"label": outcome.label, "error": str(error)}
        out["residual_variance"][outcome.column]["warnings"] = caught.messages
    for check in CHECKS:
        if check.column not in sub.columns:
            continue
        try:
            row = welch_test(sub, check.column, factor, levels=levels[factor], participant="participant")
            out["manipulation_checks"][check.column] = {"label": check.label, "unit": check.unit, **_records(row)[0]}
        except (*_DATA_ERRORS, ValueError) as error:
            out["manipulation_checks"][check.column] = {"label": check.label, "error": str(error)}
    return out


def _moderator(frame: pd.DataFrame, factor: str | None, levels: dict, pair: tuple[str, str], alpha: float):
    """Speed as moderator of Human AA; returns (json, differences frame, quantiles frame)."""
    a, b = pair
    with _Warnings() as caught:
        try:
            result = moderator_contrasts(
                frame, "human_aa_m_s2", moderator="speed", within="algorithm", between=factor, levels=levels
            )
        except _DATA_ERRORS as error:
            return {"error": str(error), "warnings": caught.messages}, None, None
    table = result.contrasts
    planned = []
    for row in table.itertuples(index=False):
        if {row.level_a, row.level_b} != {a, b}:
            continue
        sign = 1.0 if row.level_a == a else -1.0
        planned.append(
            {
                "between_level": row.between_level,
                "percentile": row.percentile,
                "speed": row.moderator_value,
                "contrast": f"{a} - {b}",
                "estimate": sign * row.estimate,
                "se": row.se,
                "df": row.df,
                "t": sign * row.t,
                "p_value": row.p_value,
                "p_adj": row.p_adj,
            }
        )
    diffs = paired_differences(frame, "human_aa_m_s2", level_a=a, level_b=b, moderator="speed", between=factor)
    data = {
        "outcome": "human_aa_m_s2",
        "moderator": "participant mean walking speed (m/s)",
        "formula": model_formula(result.fit),
        "quantiles": _records(result.quantiles),
        "highest_interaction": _clean(result.highest_interaction),
        "planned": _clean(planned),
        "contrasts": _records(table),
        "differences": _records(diffs),
        "warnings": caught.messages,
    }
    return data, diffs, result.quantiles


def _summary(trials: pd.DataFrame, participants: pd.DataFrame | None, outcomes, factor: str | None) -> dict:
    with_data = sorted(set(trials["participant"].astype(str)))
    out: dict = {"trials_analysed": int(len(trials)), "participants_with_data": len(with_data)}
    several = participants is not None and "study" in participants and participants["study"].nunique() > 1
    if participants is not None:
        inc = participants[participants["included"].astype(bool)]
        exc = participants[~participants["included"].astype(bool)]
        shown = ("code", "status", "reason", "between_level") + (("study",) if several else ())
        out["participants"] = {
            "enrolled": int(len(participants)),
            "included": int(len(inc)),
            "excluded": int(len(exc)),
            "excluded_list": _records(exc.loc[:, [c for c in shown if c in exc]]),
            "included_without_data": sorted(set(inc["code"].astype(str)) - set(with_data)),
        }
    if several:
        # a level drawn from another study: how many participants came from each study
        sources = trials["source_study"].astype(str) if "source_study" in trials else None
        out["participants_by_study"] = {
            str(name): {
                "enrolled": int(len(rows)),
                "included": int(rows["included"].astype(bool).sum()),
                "with_data": int(trials.loc[sources == str(name), "participant"].nunique())
                if sources is not None
                else None,
                "levels": sorted({str(v) for v in rows["between_level"].dropna()}),
            }
            for name, rows in participants.groupby("study", sort=False)
        }
    counts = trials.groupby("condition").size()
    out["trials_by_condition"] = {str(k): int(v) for k, v in counts.items()}
    if factor is not None:
        per = trials.groupby("between_level")["participant"].nunique()
        out["participants_by_level"] = {str(k): int(v) for k, v in per.items()}
    out["outcomes"] = [
        {
            "column": o.column,
            "label": o.label,
            "n": int(trials[o.column].notna().sum()) if o.column in trials else 0,
            "missing": int(trials[o.column].isna().sum()) if o.column in trials else int(len(trials)),
            "recorded": o.column in trials,
        }
        for o in outcomes
    ]
    return out


def _check_inputs(trials, study, participants, encounters, positions) -> None:
    if not isinstance(trials, pd.DataFrame):
        raise ValueError(f"trials must be a pandas DataFrame, got {type(trials).__name__}")
    missing = [c for c in TRIAL_ID_COLUMNS if c not in trials.columns]
    if missing:
        raise ValueError(f"trials lacks columns {missing} (needs {list(TRIAL_ID_COLUMNS)} plus outcomes)")
    if not isinstance(study, dict) or "name" not in study or "conditions" not in study:
        raise ValueError("study must be a dict with 'name' and 'conditions' (and optionally 'between_factor')")
    if participants is not None:
        need = ("code", "status", "included")
        if not isinstance(participants, pd.DataFrame) or any(c not in participants for c in need):
            raise ValueError(f"participants must be a DataFrame with columns {list(need)}")
    if encounters is not None and (
        not isinstance(encounters, pd.DataFrame)
        or any(c not in encounters for c in ("participant", "condition", "follows_convention"))
    ):
        raise ValueError("encounters must be a DataFrame with participant, condition and follows_convention")
    if positions is not None and (
        not isinstance(positions, pd.DataFrame) or any(c not in positions for c in ("condition", "agent", "x", "y"))
    ):
        raise ValueError("positions must be a DataFrame with condition, agent, x and y")


# ---------------------------------------------------------------------------------------------- sections


@dataclass(frozen=True)
class _Prepared:
    """The trials table in model form: ``algorithm``/``order`` columns, the factor column and level orders."""

    frame: pd.DataFrame
    conditions: list[str]
    factor_def: dict | None
    factor: str | None
    levels: dict[str, list[str]]
    level_names: list[str | None]


def _prepare(trials: pd.DataFrame, study: dict, outcomes) -> _Prepared:
    conditions = [str(c) for c in study["conditions"]]
    factor_def = study.get("between_factor") or None
    factor = None
    if factor_def:
        name = str(factor_def["name"])
        factor = (
            name
            if name not in {"participant", "algorithm", "order", "speed", *(o.column for o in outcomes)}
            else "between"
        )
    frame = trials.copy()
    frame["participant"] = frame["participant"].astype(str)
    frame["algorithm"] = frame["condition"].astype(str)
    positions_seen = sorted({int(p) for p in frame["position"].dropna()})
    frame["order"] = frame["position"].map(lambda p: str(int(p)) if pd.notna(p) else None)
    levels: dict[str, list[str]] = {
        "algorithm": [c for c in conditions if c in set(frame["algorithm"])]
        + sorted(set(frame["algorithm"]) - set(conditions)),
        "order": [str(p) for p in positions_seen],
    }
    level_names: list[str | None] = [None]
    if factor:
        declared = [str(v) for v in factor_def.get("levels", [])]
        seen = [v for v in dict.fromkeys(frame["between_level"].dropna().astype(str))]
        levels[factor] = [v for v in declared if v in seen] + [v for v in seen if v not in declared]
        frame[factor] = frame["between_level"].astype(object).where(frame["between_level"].notna(), None)
        level_names = levels[factor] or [None]
    if "human_mean_speed_m_s" in frame:
        frame["speed"] = frame.groupby("participant")["human_mean_speed_m_s"].transform("mean")
    return _Prepared(frame, conditions, factor_def, factor, levels, level_names)


def study_section(study: dict, prep: _Prepared) -> dict:
    """The study's identity, conditions and between-subjects factor."""
    factor_def = prep.factor_def
    return {
        "id": study.get("id"),
        "name": study["name"],
        "conditions": prep.conditions,
        "condition_labels": dict(study.get("condition_labels") or {}),
        "between_factor": {
            "name": factor_def["name"],
            "levels": list(factor_def.get("levels", [])),
            "column": prep.factor,
        }
        if factor_def
        else None,
        "level_source": _clean(study.get("level_source")) if factor_def else None,
        "virtual": bool(study.get("virtual", False)),
    }


_ADJUST_TEXT = {
    "bh": "Benjamini-Hochberg",
    "holm": "Holm",
    "bonferroni": "Bonferroni",
    "tukey": "Tukey (studentized range)",
    "none": "none",
}
_DF_TEXT = {
    "satterthwaite": "Satterthwaite (analytic gradient, inverse observed REML information)",
    "kenward-roger": "Kenward-Roger (adjusted covariance and df, as pbkrtest)",
    "asymptotic": "asymptotic (z tests, infinite df)",
}


def settings_section(opts: _Options) -> dict:
    """The conventions every number follows (significance level, adjustment, df, weights, letters)."""
    letters = "compact letter display (Piepho 2004), " + (
        "highest EMM first; levels differing from no other level get no letters"
        if opts.letters == "paper"
        else "levels in model order, every level gets letters (R's multcompView)"
    )
    ci = {"none": "unadjusted", "tukey": "Tukey-adjusted"}.get(opts.adjust, "Bonferroni-adjusted")
    return {
        "alpha": opts.alpha,
        "p_adjust": f"{_ADJUST_TEXT[opts.adjust]}, within each outcome (and level) over all pairwise comparisons",
        "df": _DF_TEXT[opts.df],
        "conf_level": 0.95,
        "emm_weights": "equal over order positions",
        "estimation": "REML for estimates, ML refits for likelihood-ratio tests of fixed effects",
        "letters": letters,
        "contrast_ci": f"95 % intervals of the pairwise differences, {ci} (as emmeans)",
        "anova": "type III F tests (lmerTest's contrasts), Satterthwaite and Kenward-Roger df",
        "effect_sizes": "pairwise differences / residual SD, SE including the SD's uncertainty on "
        "df.residual (emmeans' eff_size); Nakagawa marginal and conditional R2; ICC",
        "diagnostics": "conditional residuals (QQ, against fitted, spread per algorithm); Cook's distance of "
        "the fixed effects per participant left out (cut-off 4 / participants)",
    }


def methods_section(factor: str | None) -> dict:
    """The model behind each section, in lme4 notation."""
    return {
        "within": "outcome ~ algorithm + order + (1 | participant)",
        "interaction": f"outcome ~ algorithm * {factor} + order + (1 | participant) vs outcome ~ algorithm + "
        f"{factor} + order + (1 | participant), ML, algorithms present at every level"
        if factor
        else None,
        "residual_variance": f"outcome ~ algorithm * {factor} + order + (1 | participant), REML, residual "
        f"variance by {factor} (varIdent) vs common"
        if factor
        else None,
        "moderator": "human_aa_m_s2 ~ algorithm * " + (f"{factor} * " if factor else "") + "speed + order + "
        "(1 | participant), speed = participant mean walking speed; contrasts at its 25/50/75th "
        "percentiles",
        "conventions": "exact two-sided binomial test of the share of passed encounters on the conventional "
        "side against 50 %",
        "conventions_glmm": "follows_convention ~ algorithm + (1 | participant), binomial GLMM (logit), "
        f"adaptive Gauss-Hermite quadrature with {GLMM_AGQ} points; Wald tests",
    }


def data_summary_section(prep: _Prepared, participants: pd.DataFrame | None, outcomes) -> dict:
    """Participants enrolled, included and excluded; trials per algorithm; values and gaps per outcome."""
    return _summary(prep.frame, participants, outcomes, prep.factor)


def within_section(prep: _Prepared, outcomes, opts: _Options, *, figures: bool) -> tuple[list[dict], dict, dict]:
    """Per level of the between factor (or once): every outcome's model, ANOVA, EMMs, contrasts with
    intervals, letters, effect sizes and diagnostics.

    Returns the blocks, the EMM and diagnostics figures and their metadata.
    """
    from analysis import figures as figs_mod

    blocks, figs, meta = [], {}, {}
    factor = prep.factor
    for level in prep.level_names:
        sub = prep.frame if level is None else prep.frame[prep.frame[factor] == level]
        block = {"level": level or "", "n_participants": int(sub["participant"].nunique()), "outcomes": {}}
        for outcome in outcomes:
            result, tables = _within(sub, outcome, prep.levels, opts)
            block["outcomes"][outcome.column] = result
            if figures and tables is not None:
                name = f"emm_{_slug(level or 'all')}_{outcome.column}"
                title = outcome.label + (f" ({factor}={level})" if level else "")
                ylabel = f"EMM [{outcome.unit}]" if outcome.unit else "EMM"
                figs[name] = figs_mod.emm_figure(tables[0], tables[1], title=title, ylabel=ylabel, alpha=opts.alpha)
                meta[name] = {
                    "title": f"EMMs with 95 % CI: {title}",
                    "kind": "emm",
                    "level": level or "",
                    "outcome": outcome.column,
                }
                name = f"diagnostics_{_slug(level or 'all')}_{outcome.column}"
                figs[name] = figs_mod.diagnostics_figure(
                    tables[2], tables[3], title=title, levels=tables[0]["level"].tolist()
                )
                meta[name] = {
                    "title": f"Diagnostics: {title} (conditional residuals; Cook's distance per participant)",
                    "kind": "diagnostics",
                    "level": level or "",
                    "outcome": outcome.column,
                }
        blocks.append(block)
    return blocks, figs, meta


def between_section(prep: _Prepared, outcomes) -> dict:
    """Interaction LRT, residual variance per level and manipulation checks across the between factor."""
    return _between(prep.frame, prep.factor, outcomes, prep.levels, prep.conditions)


def moderator_section(
    prep: _Prepared, pair: tuple[str, str], alpha: float, *, figures: bool
) -> tuple[dict, dict, dict]:
    """Walking speed as moderator of Human AA; returns the numbers, the difference figure and its metadata."""
    from analysis import figures as figs_mod

    factor = prep.factor if prep.factor and len(prep.levels.get(prep.factor, [])) >= 2 else None
    a, b = pair
    mod, diffs, quantiles = _moderator(prep.frame, factor, prep.levels, pair, alpha)
    figs, meta = {}, {}
    if figures and diffs is not None and len(diffs):
        figs["difference_human_aa"] = figs_mod.difference_figure(
            diffs,
            percentiles=quantiles,
            ylabel=f"Human AA {a} - {b} (m/s^2)",
            title=f"Participant-level Human AA difference {a} - {b}",
        )
        meta["difference_human_aa"] = {
            "title": f"Human AA {a} - {b} per participant against mean walking speed (dashed: pooled "
            "25/50/75th percentiles)",
            "kind": "difference",
        }
    return mod, figs, meta


def _convention_frame(prep: _Prepared, encounters: pd.DataFrame) -> tuple[pd.DataFrame, str | None]:
    factor = prep.factor
    enc = encounters.rename(columns={"condition": "algorithm"})
    enc["algorithm"] = pd.Categorical(enc["algorithm"].astype(str), categories=prep.levels["algorithm"])
    if "passed" in enc:
        enc = enc[enc["passed"].astype(bool)]
    split = None
    if factor and "between_level" in enc and enc["between_level"].notna().any():
        enc = enc.rename(columns={"between_level": factor})
        split = factor
    return enc, split


def conventions_section(prep: _Prepared, encounters: pd.DataFrame) -> list[dict]:
    """Share of passed encounters on the conventional side per algorithm, binomial test against 50 %."""
    enc, split = _convention_frame(prep, encounters)
    return _records(convention_tests(enc, by="algorithm", split=split))


#: Quadrature points of the passing-side GLMM (adaptive Gauss-Hermite; 1 would be Laplace).
GLMM_AGQ = 10


def conventions_glmm_section(prep: _Prepared, encounters: pd.DataFrame) -> list[dict]:
    """Passing side as a binomial GLMM: ``follows_convention ~ algorithm + (1 | participant)``, per level
    of the between factor; the probability per algorithm (participant intercept 0) with its Wald test
    against 50 %, and the Wald test of algorithm."""
    enc, split = _convention_frame(prep, encounters)
    enc = enc.assign(follows_convention=enc["follows_convention"].astype(float), algorithm=enc["algorithm"].astype(str))
    out = []
    for level in [None] if split is None else prep.levels[split]:
        sub = enc if level is None else enc[enc[split] == level]
        entry: dict = {"by": "" if level is None else f"{split}={level}"}
        formula = "follows_convention ~ algorithm"
        entry["formula"] = f"{formula} + (1 | participant), binomial (logit)"
        entry["n_agq"] = GLMM_AGQ
        algos = [a for a in prep.levels["algorithm"] if a in set(sub["algorithm"])]
        try:
            if len(algos) < 2:
                raise InsufficientDataError(f"passing side: {len(algos)} algorithm(s) with encounters; needs 2")
            fit = fit_binomial_glmm(sub, formula, n_agq=GLMM_AGQ, levels={"algorithm": algos})
        except (*_DATA_ERRORS, ValueError) as error:
            entry["error"] = str(error)
            out.append(entry)
            continue
        cols = [i for i, c in enumerate(fit.design.columns) if c.startswith("algorithm")]
        b, V = fit.beta[cols], fit.cov_beta[np.ix_(cols, cols)]
        wald = float(b @ np.linalg.solve(V, b))
        entry.update(
            {
                "n_obs": fit.n_obs,
                "n_groups": fit.n_groups,
                "sd_participant": fit.sigma,
                "loglik": fit.loglik,
                "fixed_effects": _records(
                    pd.DataFrame(
                        {"term": fit.design.columns, "estimate": fit.beta, "se": np.sqrt(np.diag(fit.cov_beta))}
                    )
                ),
                "probabilities": _records(glmm_probabilities(fit, "algorithm")),
                "algorithm_wald": {"chisq": wald, "df": len(cols), "p_value": float(stats.chi2.sf(wald, len(cols)))},
                "notes": list(fit.notes),
            }
        )
        out.append(entry)
    return out


def sensitivity_section(prep: _Prepared, d_c: float = 0.8, d0: float = 0.45) -> dict:
    """The paper's sensitivity checks: the strategy ranking of conflict-resolution time at each comfort
    threshold d_c and of R_robot at d0 +/- 0.1 m, on participant means; only the tables whose columns the
    trials carry (the measures of ``analysis.trial_measures``)."""
    frame = prep.frame
    out = {}
    checks = (
        ("conflict_resolution_time_s", [crt_column(d) for d in DC_SENSITIVITY], crt_sensitivity, {"d_c": d_c}),
        ("robot_responsibility", [d0_column(off) for off in D0_SENSITIVITY], responsibility_sensitivity, {"d0": d0}),
    )
    for measure, columns, check, headline in checks:
        if frame.empty or not all(c in frame for c in columns):
            continue
        table = check(frame, by="algorithm", participant="participant", **headline)
        if table.empty:
            continue
        levels = []
        for value, rows in table.groupby("value", sort=True):
            levels.append(
                {
                    "value": float(value),
                    "ranking": rows["ranking"].iloc[0],
                    "same_ranking_as_headline": bool(rows["same_ranking_as_headline"].iloc[0]),
                    "means": {r.strategy: r.mean for r in rows.itertuples()},
                }
            )
        out[measure] = {
            "parameter": table["parameter"].iloc[0],
            "headline": next(iter(headline.values())),
            "unit_of_analysis": table["unit_of_analysis"].iloc[0],
            "stable": all(level["same_ranking_as_headline"] for level in levels),
            "levels": levels,
        }
    return out


def density_section(prep: _Prepared, positions: pd.DataFrame) -> tuple[dict, dict]:
    """Trajectory density maps per level (figures and their metadata; no numbers)."""
    from analysis import figures as figs_mod

    figs, meta = {}, {}
    pos = positions.rename(columns={"condition": "algorithm"})
    extent = (float(pos["y"].min()), float(pos["y"].max()), float(pos["x"].min()), float(pos["x"].max()))
    for level in prep.level_names:
        sub = pos if level is None or "between_level" not in pos else pos[pos["between_level"] == level]
        if sub.empty or not (extent[1] > extent[0] and extent[3] > extent[2]):
            continue
        name = f"density_{_slug(level or 'all')}"
        order = [c for c in prep.levels["algorithm"] if c in set(sub["algorithm"].astype(str))]
        figs[name] = figs_mod.density_figure(sub, levels=order, extent=extent)
        meta[name] = {
            "title": "Trajectory density: robot (blue contours), participants (orange heatmap)"
            + (f", {prep.factor}={level}" if level else ""),
            "kind": "density",
        }
    return figs, meta


def build_report(
    trials: pd.DataFrame,
    *,
    study: dict,
    participants: pd.DataFrame | None = None,
    encounters: pd.DataFrame | None = None,
    positions: pd.DataFrame | None = None,
    outcomes=OUTCOMES,
    alpha: float = 0.05,
    contrast_pair: tuple[str, str] = ("NL", "SM"),
    figures: bool = True,
    notes=(),
    df: str = "satterthwaite",
    adjust: str = "bh",
    letters: str = "paper",
) -> StudyReport:
    """Run every analysis of the seed paper on a study's tables.

    Parameters
    ----------
    trials : DataFrame
        One row per analysed trial: ``participant``, ``condition`` (algorithm), ``position`` (1-based
        order position), ``between_level`` (None without a between factor) and the outcome columns
        (``OUTCOMES``; missing columns are reported as not recorded, missing values are dropped per
        model), plus ``human_mean_speed_m_s`` and ``robot_aa_m_s2`` for the Study 2 analyses; optional
        ``source_study``: the study each participant was enrolled in, when a level is drawn from another
        study (``participant`` must then name each person once across both).
    study : dict
        ``name``, ``conditions`` (codes in design order), optional ``id``, ``condition_labels``,
        ``between_factor`` (``{"name": ..., "levels": [...]}``) and ``level_source`` (a level of that
        factor drawn from another study: ``level``, ``factor``, ``study`` (its name),
        ``shared_conditions``, ...; shown in the report as given).
    participants : DataFrame, optional
        ``code``, ``status``, ``reason``, ``between_level``, ``included``: everyone enrolled, for the
        data summary (included and excluded with reasons); optional ``study`` (participants counted
        per study when there are several).
    encounters : DataFrame, optional
        Passed encounters: ``participant``, ``condition``, ``between_level``, ``follows_convention``.
    positions : DataFrame, optional
        Subsampled positions: ``condition``, ``between_level``, ``agent`` (robot/human), ``x``, ``y``.
    outcomes : sequence of Outcome, default OUTCOMES
    alpha : float, default 0.05
        Significance level of the letters and figure bars.
    contrast_pair : (str, str), default ("NL", "SM")
        The planned contrast of the walking-speed analysis and difference figure.
    figures : bool, default True
        Build the figures (False: numbers only).
    notes : sequence of str
        Messages about the data gathering (e.g. trials left out), shown first.
    df : {"satterthwaite", "kenward-roger", "asymptotic"}, default "satterthwaite"
        Degrees of freedom of the EMMs, contrasts and effect sizes (the ANOVA table has both
        Satterthwaite and Kenward-Roger).
    adjust : {"bh", "holm", "bonferroni", "tukey", "none"}, default "bh"
        Adjustment of the pairwise p-values (within outcome and level) and, as emmeans does, of their
        intervals (Bonferroni intervals for BH and Holm).
    letters : {"paper", "multcompview"}, default "paper"
        ``"paper"``: ``a`` for the group of the highest EMM, no letters for a level that differs from no
        other (the seed paper's tables); ``"multcompview"``: R's ``multcompLetters`` (levels in model
        order, every level lettered). See :func:`analysis.letters.letters_table`.

    Returns
    -------
    StudyReport
        ``data`` holds every number (see ``REPORT_SCHEMA``); a model the data cannot support gets an
        ``error`` entry with the reason instead of numbers.

    References
    ----------
    Seed paper, "Analysis" and "Exploratory Analysis" (Studies 1 and 2) and "Discussion" (conventions).
    """
    _check_inputs(trials, study, participants, encounters, positions)
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must be in (0, 1), got {alpha}")
    from analysis.comparisons import ADJUSTMENTS
    from analysis.satterthwaite import check_df_method

    check_df_method(df)
    if adjust not in ADJUSTMENTS:
        raise ValueError(f"adjust must be one of {ADJUSTMENTS}, got {adjust!r}")
    if letters not in LETTER_CONVENTIONS:
        raise ValueError(f"letters must be one of {LETTER_CONVENTIONS}, got {letters!r}")
    opts = _Options(alpha, df, adjust, letters)
    messages: list[str] = [str(n) for n in notes]
    outcomes = tuple(outcomes)
    present = [o for o in outcomes if o.column in trials.columns]
    for o in outcomes:
        if o not in present:
            messages.append(f"{o.label} ({o.column}) is not in the data; not analysed")
    prep = _prepare(trials, study, outcomes)
    frame, factor, levels = prep.frame, prep.factor, prep.levels

    data: dict = {
        "schema": REPORT_SCHEMA,
        "generated_at": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "study": study_section(study, prep),
        "software": _software(),
        "settings": settings_section(opts),
        "methods": methods_section(factor),
        "data_summary": data_summary_section(prep, participants, outcomes),
        "within": [],
        "between": None,
        "moderator": None,
        "conventions": None,
        "figures": {},
        "messages": messages,
    }
    figs: dict = {}

    if frame.empty or frame["participant"].nunique() < 2:
        messages.append(
            f"{frame['participant'].nunique()} participant(s) with completed trials; the models need at least 2 "
            "(with repeated measures)"
        )

    data["within"], new_figs, meta = within_section(prep, present, opts, figures=figures)
    figs.update(new_figs)
    data["figures"].update(meta)

    if factor and len(levels.get(factor, [])) >= 2:
        data["between"] = between_section(prep, present)
    elif factor:
        messages.append(f"only {levels.get(factor, [])} of {factor} have data; between-subjects analyses skipped")

    a, b = contrast_pair
    if "speed" in frame and "human_aa_m_s2" in frame and {a, b} <= set(levels["algorithm"]):
        data["moderator"], new_figs, meta = moderator_section(prep, (a, b), alpha, figures=figures)
        figs.update(new_figs)
        data["figures"].update(meta)
    else:
        messages.append(f"walking-speed moderator analysis skipped (needs Human AA, walking speed, {a} and {b})")

    if encounters is not None and len(encounters):
        data["conventions"] = conventions_section(prep, encounters)
        data["conventions_glmm"] = conventions_glmm_section(prep, encounters)
    else:
        messages.append("no encounters with passing sides; convention tests skipped")

    data["sensitivity"] = sensitivity_section(prep)

    if figures and positions is not None and len(positions):
        new_figs, meta = density_section(prep, positions)
        figs.update(new_figs)
        data["figures"].update(meta)
    data["models_fitted"] = _count_models(data)
    data["warnings"] = _all_warnings(data)
    return StudyReport(_clean(data), figs)


def _all_warnings(data: dict) -> list[dict]:
    """Every fit warning of the report with where it arose (section, level, outcome)."""
    out = []
    for block in data["within"]:
        for column, res in block["outcomes"].items():
            for message in res.get("warnings", []):
                out.append({"section": "within", "level": block["level"], "outcome": column, "message": message})
    for key in ("interaction", "residual_variance"):
        for column, res in ((data.get("between") or {}).get(key) or {}).items():
            for message in res.get("warnings", []):
                out.append({"section": key, "level": "", "outcome": column, "message": message})
    for message in (data.get("moderator") or {}).get("warnings", []):
        out.append({"section": "moderator", "level": "", "outcome": "human_aa_m_s2", "message": message})
    for entry in data.get("conventions_glmm") or []:
        for message in entry.get("notes", []):
            out.append(
                {
                    "section": "conventions_glmm",
                    "level": entry["by"],
                    "outcome": "follows_convention",
                    "message": message,
                }
            )
    return out


def _count_models(data: dict) -> int:
    """Mixed-model fits behind the numbers: 1 per within model, 2 per LRT or variance comparison, 3 for
    the moderator (REML for the contrasts, ML with and without the highest interaction)."""
    n = sum("error" not in r for block in data["within"] for r in block["outcomes"].values())
    between = data.get("between") or {}
    for key in ("interaction", "residual_variance"):
        n += 2 * sum("error" not in r for r in between.get(key, {}).values())
    if data.get("moderator") and "error" not in data["moderator"]:
        n += 3
    return n
