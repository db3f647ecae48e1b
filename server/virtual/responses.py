"""The declared questionnaire response model "paper-ordinal": simulated participants answer every item due.

They answer through the tablet's own path (show the page, save each instrument's page, submit the step:
``server.study.views``), so every answer passes the same validation and lands in the same tables as a
real participant's. The answers come from a stated generative model calibrated to the seed paper's
subjective results (docs/virtual.md, "The paper-ordinal response model", has every number and its source):

**Ordinal items**: a mixed-effects cumulative-logit model with unit-spaced thresholds. For an item of
construct *c* (``CONSTRUCTS``) asked after a trial with strategy *a*::

    y* = theta[c, a, distracted] + u[p, family] + v[p, trial, family] + contact * shift[c] + tau * L
    Y  = clip(floor(y* + 1/2), min, max)      i.e.  P(Y <= k) = logistic((k + 1/2 - eta) / tau)

``u`` is the participant's intercept (drawn once), ``v`` the trial's shock shared by one family's items
(e.g. the six RoSAS Competence items), ``L`` standard logistic item noise, ``tau`` = :data:`ITEM_NOISE`.
``theta`` is solved so the expected answer, marginal over participants, is the paper's mean
(:func:`latent_location`); the family SDs so the answered participant and residual variances are the
paper's (:func:`answer_moments`). The model reads one thing of the trial: whether ``min_separation`` fell
to the combined radius (a contact, :data:`CONTACT_SHIFT`).

**Other items**: demographics from the paper's cohort descriptions; a choice with a ``key`` (quiz,
comprehension or attention check) correct with probability :data:`P_CORRECT`; optional free text blank,
required free text :data:`DECLARED_TEXT`; items of an instrument (id, version) not in :data:`MODELLED`
uniform over their allowed answers (:data:`FALLBACK`). The schema has no reverse-keyed flag: each
modelled item's target is in its own direction.

**Seeded**: a participant's draws come from ``SeedSequence([STREAM, seed, participant index])``, each
page's from the same plus the step and instrument, so one seed gives the same answers in any page order.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from sqlmodel import Session

from controller import PAPER_HALLWAY
from server.study import views
from server.study.instruments import Instrument, Item, get_instrument
from server.study.plan import session_state

NAME = "paper-ordinal"
STREAM = 0x7E5
"""Keeps the response draws apart from the trial draws made from the same study seed."""

STRATEGIES = ("SM", "DPL", "PL", "NL", "GL")

#: Every number taken from the seed paper, with where it stands.
PAPER = {
    # Study 1, Table "Estimated means (EMMs, 95% CI) of RoSAS Competence and Discomfort ratings".
    "competence": {"SM": 5.75, "DPL": 5.66, "PL": 5.05, "NL": 5.05, "GL": 4.62},
    "competence_ci": {
        "SM": (5.19, 6.31),
        "DPL": (5.11, 6.22),
        "PL": (4.49, 5.61),
        "NL": (4.50, 5.61),
        "GL": (4.06, 5.17),
    },
    "discomfort": {"SM": 2.52, "DPL": 2.30, "PL": 2.95, "NL": 2.53, "GL": 3.09},
    "discomfort_ci": {
        "SM": (2.04, 2.99),
        "DPL": (1.83, 2.78),
        "PL": (2.48, 3.43),
        "NL": (2.06, 3.01),
        "GL": (2.62, 3.57),
    },
    "participants": 45,
    # Study 2 "Exploratory Analysis": residual variance (no distraction, distraction).
    "residual_variance": {"competence": (1.24, 1.01), "discomfort": (0.71, 0.46)},
    # Study 2 "Analysis": mental demand (mean, 95 % CI half-width) without / with distraction, on DPL, SM, NL.
    "mental_demand": {"none": (4.14, 0.60), "distraction": (8.58, 0.72)},
    "mental_demand_trials": 135,
    # Study 2 "Analysis": 91.1 % of participants scored perfectly on the listening task; the paper does not
    # say how many questions: this project's three passages have three each.
    "quiz_perfect": 0.911,
    "quiz_questions": 9,
    # Study 1 / Study 2 "Analysis": the cohorts.
    "cohort": {
        False: {
            "age": (22.42, 2.75),
            "gender": {"male": 32, "female": 12, "prefer_not_to_say": 1},
            "fam": (3.68, 1.03),
        },
        True: {"age": (23.55, 4.05), "gender": {"male": 28, "female": 17}, "fam": (3.40, 0.91)},
    },
}

# Declared, not from the paper.
ITEM_NOISE = 0.5
"""tau: the logistic item noise, in scale points (an item's own SD about 0.9 points)."""
DISTRACTED_EFFECT = 0.5
"""Share of the strategy effects a distracted participant's answers keep."""
CONTACT_SHIFT = 0.25
"""Latent shift of a contact trial, as a share of the affected item's scale width."""
DECLARED_TEXT = "(virtual participant: no free-text answer)"
FALLBACK = "uniform"
"""Items of instruments the model does not know: uniform over the allowed answers."""
P_CORRECT = PAPER["quiz_perfect"] ** (1.0 / PAPER["quiz_questions"])
"""0.911 ** (1/9): 91.1 % of Study 2's participants answered every question of the listening task, taken
as the nine questions of this project's three passages (``distraction_quiz_a``-``c``)."""
Z95 = 1.959964


@dataclass(frozen=True)
class Family:
    """Items sharing a participant intercept and a trial shock (SDs in scale points)."""

    sd_participant: float
    sd_trial: float
    sd_trial_distracted: float


@dataclass(frozen=True)
class Construct:
    """What one item measures: its target mean per strategy (not distracted), its family, how a contact
    moves it (+1 up, -1 down, 0 not at all) and its shift under distraction."""

    family: str
    low: int
    high: int
    means: dict[str, float]
    contact: int = 0
    distracted_shift: float = 0.0

    @property
    def grand(self) -> float:
        return sum(self.means.values()) / len(self.means)

    def target(self, strategy: str | None, distracted: bool) -> float:
        mean = self.means.get(strategy, self.grand) if strategy else self.grand
        if distracted:
            mean = self.grand + DISTRACTED_EFFECT * (mean - self.grand) + self.distracted_shift
        return mean


_NODES, _WEIGHTS = np.polynomial.hermite_e.hermegauss(48)
_WEIGHTS = _WEIGHTS / _WEIGHTS.sum()
_NODES2, _WEIGHTS2 = np.polynomial.hermite_e.hermegauss(24)
_WEIGHTS2 = _WEIGHTS2 / _WEIGHTS2.sum()


def expected_answer(location: float, sd: float, low: int, high: int, tau: float = ITEM_NOISE) -> float:
    """E[Y] of the cumulative-logit item at latent ``location`` with a N(0, sd²) random effect."""
    eta = location + sd * _NODES
    cuts = np.arange(low, high) + 0.5
    below = 1.0 / (1.0 + np.exp(-np.clip((cuts[:, None] - eta[None, :]) / tau, -60, 60)))
    return float(np.dot(high - below.sum(axis=0), _WEIGHTS))


@cache
def latent_location(target: float, sd: float, low: int, high: int, tau: float = ITEM_NOISE) -> float:
    """The location whose expected answer is ``target`` (bisection; the expectation rises with it)."""
    if not low < target < high:
        raise ValueError(f"target must lie strictly inside ({low}, {high}), got {target}")
    lo, hi = low - 10 * (sd + tau) - 5, high + 10 * (sd + tau) + 5
    for _ in range(100):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if expected_answer(mid, sd, low, high, tau) < target else (lo, mid)
    return (lo + hi) / 2


def _mean(values) -> float:
    values = list(values)
    return sum(values) / len(values)


def strain_index() -> dict[str, float]:
    """(Discomfort - its mean) - (Competence - its mean) per strategy, in RoSAS points."""
    comp, disc = PAPER["competence"], PAPER["discomfort"]
    return {a: (disc[a] - _mean(disc.values())) - (comp[a] - _mean(comp.values())) for a in STRATEGIES}


def _constructs() -> dict[str, Construct]:
    comp, disc, strain = PAPER["competence"], PAPER["discomfort"], strain_index()
    rel_disc = (_mean(disc.values()) - 1) / 8
    rel_comp = (_mean(comp.values()) - 1) / 8
    tlx_level = PAPER["mental_demand"]["none"][0] - 20 / 8 * _mean(strain[a] for a in ("DPL", "SM", "NL"))
    tlx_strain = {a: tlx_level + 20 / 8 * strain[a] for a in STRATEGIES}
    tlx_flat = dict.fromkeys(STRATEGIES, tlx_level)
    mental = Construct("workload", 1, 21, tlx_strain, contact=1)
    distracted_mean = _mean(mental.target(a, True) for a in ("DPL", "SM", "NL"))
    return {
        "competence": Construct("competence", 1, 9, dict(comp), contact=-1),
        "discomfort": Construct("discomfort", 1, 9, dict(disc), contact=1),
        "collision_risk": Construct(
            "collision_risk", 1, 7, {a: 1 + 6 * rel_disc + 6 / 8 * strain[a] for a in STRATEGIES}, contact=1
        ),
        "legibility": Construct("legibility", 1, 7, dict.fromkeys(STRATEGIES, 1 + 6 * rel_comp), contact=-1),
        "mental_demand": Construct(
            "workload",
            1,
            21,
            tlx_strain,
            contact=1,
            distracted_shift=PAPER["mental_demand"]["distraction"][0] - distracted_mean,
        ),
        "physical_demand": Construct("workload", 1, 21, tlx_strain, contact=1),
        "frustration": Construct("workload", 1, 21, tlx_strain, contact=1),
        "workload_flat": Construct("workload", 1, 21, tlx_flat),
    }


CONSTRUCTS = _constructs()


def answer_moments(
    location: float, sd_participant: float, sd_trial: float, low: int, high: int, *, items: int = 1
) -> tuple[float, float, float, float]:
    """The answered mean of ``items`` items of one family, its participant variance, and its residual
    variance split into the trial shock's and the items' own parts (2-D Gauss-Hermite over u and v)."""
    eta = location + sd_participant * _NODES2[:, None] + sd_trial * _NODES2[None, :]
    cuts = np.arange(low, high) + 0.5
    below = 1.0 / (1.0 + np.exp(-np.clip((cuts[:, None, None] - eta[None]) / ITEM_NOISE, -60, 60)))
    below = np.concatenate([np.zeros((1, *eta.shape)), below, np.ones((1, *eta.shape))])
    p = np.diff(below, axis=0)
    y = np.arange(low, high + 1, dtype=float)[:, None, None]
    answer = (p * y).sum(axis=0)
    item_var = (p * y**2).sum(axis=0) - answer**2
    per_participant = answer @ _WEIGHTS2
    mean = float(per_participant @ _WEIGHTS2)
    var_participant = float((per_participant - mean) ** 2 @ _WEIGHTS2)
    var_trial = float(((answer - per_participant[:, None]) ** 2 @ _WEIGHTS2) @ _WEIGHTS2)
    var_items = float((item_var @ _WEIGHTS2) @ _WEIGHTS2) / items
    return mean, var_participant, var_trial, var_items


def _solve_spreads(c: Construct, level: float, var_p: float, var_r: float, items: int, sd_p: float | None = None):
    """Latent SDs (participant, trial) whose *answered* variances at ``level`` are ``var_p`` and ``var_r``
    (``sd_p`` given: only the trial SD is solved); fixed-point iteration on the variance ratios."""
    su = math.sqrt(var_p) if sd_p is None else sd_p
    sv = math.sqrt(var_r)
    for _ in range(200):
        location = latent_location(round(level, 9), round(math.hypot(su, sv), 9), c.low, c.high)
        _, p, t, noise = answer_moments(location, su, sv, c.low, c.high, items=items)
        step_u = math.sqrt(var_p / p) if sd_p is None else 1.0
        step_v = math.sqrt(max(var_r - noise, 1e-4) / max(t, 1e-6))
        su, sv = su * step_u, sv * step_v
        if abs(step_u - 1) < 1e-7 and abs(step_v - 1) < 1e-7:
            break
    if (sd_p is None and abs(p - var_p) > 0.01 * var_p) or abs(t + noise - var_r) > 0.02 * var_r:
        raise ValueError(f"{c.family}: no latent spreads give the variances {var_p:.3f}, {var_r:.3f}")
    return su, sv


def _rosas_family(scale: str) -> Family:
    """Participant variance from the EMM CI half-width (45 (halfwidth / 1.96)² - residual), residual
    variances as the paper reports them, solved for the six-item subscale score."""
    c = CONSTRUCTS[scale]
    half = _mean((hi - lo) / 2 for lo, hi in PAPER[f"{scale}_ci"].values())
    none, distracted = PAPER["residual_variance"][scale]
    var_p = PAPER["participants"] * (half / Z95) ** 2 - none
    su, sv = _solve_spreads(c, c.grand, var_p, none, 6)
    _, sv_distracted = _solve_spreads(c, c.target(None, True), var_p, distracted, 6, sd_p=su)
    return Family(su, sv, sv_distracted)


def _workload_family() -> Family:
    """Mental demand: the 135 trials' variance from its CI half-width, split in Discomfort's proportion
    of participant to residual variance (the paper gives no split for it)."""
    c = CONSTRUCTS["mental_demand"]
    (level, half), trials = PAPER["mental_demand"]["none"], PAPER["mental_demand_trials"]
    total = (half / Z95) ** 2 * trials
    disc_half = _mean((hi - lo) / 2 for lo, hi in PAPER["discomfort_ci"].values())
    share = 1 - PAPER["residual_variance"]["discomfort"][0] / (PAPER["participants"] * (disc_half / Z95) ** 2)
    su, sv = _solve_spreads(c, level, total * share, total * (1 - share), 1)
    return Family(su, sv, sv)


def _narrower(family: Family, ratio: float) -> Family:
    """``family``'s latent spreads on a scale ``ratio`` as wide (its no-distraction trial SD at both levels)."""
    return Family(ratio * family.sd_participant, ratio * family.sd_trial, ratio * family.sd_trial)


def _families() -> dict[str, Family]:
    competence, discomfort = _rosas_family("competence"), _rosas_family("discomfort")
    return {
        "competence": competence,
        "discomfort": discomfort,
        "collision_risk": _narrower(discomfort, 6 / 8),
        "legibility": _narrower(competence, 6 / 8),
        "workload": _workload_family(),
    }


FAMILIES = _families()

_ROSAS_COMPETENCE = ("capable", "responsive", "interactive", "reliable", "competent", "knowledgeable")
_ROSAS_DISCOMFORT = ("scary", "strange", "awkward", "dangerous", "awful", "aggressive")
#: (instrument, version) -> item -> construct: the items the model knows.
MODELLED: dict[tuple[str, int], dict[str, str]] = {
    ("rosas", 1): {**dict.fromkeys(_ROSAS_COMPETENCE, "competence"), **dict.fromkeys(_ROSAS_DISCOMFORT, "discomfort")},
    ("legibility", 1): {"L1": "collision_risk", "L2": "legibility"},
    ("nasa_tlx", 1): {
        "mental": "mental_demand",
        "physical": "physical_demand",
        "frustration": "frustration",
        "temporal": "workload_flat",
        "performance": "workload_flat",
        "effort": "workload_flat",
    },
    ("demographics", 1): {"age": "cohort", "gender": "cohort", "robotics_familiarity": "cohort"},
}


@dataclass(frozen=True)
class Experience:
    """What the model reads of one simulated trial: its strategy and whether the person touched the robot."""

    strategy: str | None
    contact: bool = False

    @classmethod
    def of_trial(cls, strategy: str, result: dict[str, Any]) -> Experience:
        """From :func:`server.virtual.evaluate.run_trial`'s result (its ``min_separation`` only)."""
        separation = float(result.get("min_separation", math.inf))
        return cls(strategy, separation <= PAPER_HALLWAY.combined_radius)


def _seed(*parts: int | str) -> np.random.Generator:
    words = [p if isinstance(p, int) else zlib.crc32(p.encode()) for p in parts]
    return np.random.default_rng(np.random.SeedSequence([STREAM, *words]))


class Respondent:
    """One simulated participant of the model: intercepts drawn once, answers per instrument and step."""

    def __init__(self, seed: int, index: int, *, distracted: bool) -> None:
        if not isinstance(index, int) or index < 0:
            raise ValueError(f"index must be a non-negative integer, got {index!r}")
        self.seed, self.index, self.distracted = seed, index, distracted
        rng = _seed(seed, index)
        self.intercepts = {name: float(rng.normal(0.0, fam.sd_participant)) for name, fam in sorted(FAMILIES.items())}

    def answers(self, instrument: Instrument, *, step: str, experience: Experience | None) -> dict[str, int | str]:
        """The answers to one instrument's page, ``{item: value}`` (blank optional text left out)."""
        rng = _seed(self.seed, self.index, step, instrument.id)
        known = MODELLED.get((instrument.id, instrument.version), {})
        families = sorted({CONSTRUCTS[c].family for c in known.values() if c in CONSTRUCTS})
        shocks = {f: float(rng.normal(0.0, self._sd_trial(f))) for f in families}
        out: dict[str, int | str] = {}
        for item in instrument.items:
            construct = known.get(item.id)
            if construct == "cohort":
                value = self._cohort_answer(item, rng)
            elif construct is not None:
                value = self._ordinal(CONSTRUCTS[construct], shocks, experience, rng)
            else:
                value = _fallback(item, rng)
            if value is not None:
                out[item.id] = value
        return out

    def _sd_trial(self, family: str) -> float:
        fam = FAMILIES[family]
        return fam.sd_trial_distracted if self.distracted else fam.sd_trial

    def _ordinal(self, c: Construct, shocks: dict, experience: Experience | None, rng) -> int:
        strategy = experience.strategy if experience else None
        spread = math.hypot(FAMILIES[c.family].sd_participant, self._sd_trial(c.family))
        eta = latent_location(c.target(strategy, self.distracted), spread, c.low, c.high)
        eta += self.intercepts[c.family] + shocks[c.family]
        if experience is not None and experience.contact:
            eta += c.contact * CONTACT_SHIFT * (c.high - c.low)
        return int(np.clip(math.floor(eta + ITEM_NOISE * rng.logistic() + 0.5), c.low, c.high))

    def _cohort_answer(self, item: Item, rng) -> int | str:
        cohort = PAPER["cohort"][self.distracted]
        if item.id == "age":
            mean, sd = cohort["age"]
            return int(np.clip(round(rng.normal(mean, sd)), item.min, item.max))
        if item.id == "gender":
            values, counts = zip(*cohort["gender"].items(), strict=True)
            return str(rng.choice(values, p=np.array(counts) / sum(counts)))
        mean, sd = cohort["fam"]
        eta = latent_location(mean, sd, item.min, item.max) + rng.normal(0.0, sd) + ITEM_NOISE * rng.logistic()
        return int(np.clip(math.floor(eta + 0.5), item.min, item.max))


def _fallback(item: Item, rng) -> int | str | None:
    """Keyed choices by :data:`P_CORRECT`, text as declared, everything else uniform over its answers."""
    if item.kind in ("scale", "integer"):
        return int(rng.integers(item.min, item.max + 1))
    if item.kind == "choice":
        if item.key is not None:
            wrong = [v for v in item.choice_values if v != item.key]
            return item.key if rng.random() < P_CORRECT else str(rng.choice(wrong))
        return str(rng.choice(item.choice_values))
    return DECLARED_TEXT if item.required else None


class PaperOrdinal:
    """The "paper-ordinal" response model of a virtual study run with ``seed``."""

    name = NAME

    def __init__(self, seed: int = 0) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        self.seed = seed

    def respondent(self, index: int, *, distracted: bool) -> Respondent:
        """The study's ``index``-th simulated participant (0-based, in enrolment order)."""
        return Respondent(self.seed, index, distracted=distracted)


def answer_due_questionnaires(
    session: Session, participant_id: int, respondent: Respondent, experience: Experience | None, *, actor: str
) -> int:
    """Answer every questionnaire step now due as the tablet does (show, save each page, submit); returns
    the answers stored. Invalid answers raise as they would for the tablet; nothing bypasses validation."""
    stored = 0
    while (step := session_state(session, participant_id).current) is not None and step.kind == "questionnaire":
        shown = views.tablet_state(session, participant_id, actor=actor)
        for page in shown.instruments:
            instrument = get_instrument(page.id, page.version)
            answers = respondent.answers(instrument, step=shown.step, experience=experience)
            views.save_page(session, participant_id, step=shown.step, instrument=page.id, answers=answers)
        stored += views.submit_step(session, participant_id, step=shown.step, extra=None, actor=actor)
    return stored
