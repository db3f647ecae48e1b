"""The controller's per-tick internals as a table: what it believed, planned and paid at every tick.

One row per recorded tick that carries the controller's explanation (``controller.Debug``): strategy
phase, the intents with their belief and the true one, the passing side and lane, every cost term's
sample-weighted average, the chosen plan's states and the cheapest rollouts' costs. The rollouts' states
are in the trial's MCAP and 3D replay, not here: they are N x T points a tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import pyarrow as pa

from controller import Debug
from server.exports.tables import ColumnDoc, column_docs, records_table

MAX_INTENTS = 3
"""Intent columns kept per tick: every strategy of the paper has at most three (PL/DPL: left, right, end)."""


FIXED_COLUMNS = column_docs(
    [
        ("t", "float", "s", "trial time of the tick"),
        ("strategy", "string", "", "strategy the controller ran (GL, PL, DPL, SM, NL, ...)"),
        ("phase", "string", "", "mission phase: waiting, driving, turning, done"),
        ("traversal", "int", "", "traversal number"),
        ("g_star", "int", "", "index of the true intent g* (empty without intents)"),
        *(
            row
            for k in range(MAX_INTENTS)
            for row in (
                (f"intent_{k}", "string", "", f"name of intent {k} (empty if the strategy has fewer)"),
                (f"intent_{k}_x", "float", "m", f"world x of intent {k}"),
                (f"intent_{k}_y", "float", "m", f"world y of intent {k}"),
                (f"belief_{k}", "float", "", f"the observer model's probability of intent {k}"),
            )
        ),
        ("passing_side", "string", "", "side the chosen plan passes the person on, robot frame (left/right)"),
        ("lane", "string", "", "world lane of the chosen intent (left = x < 0, right = x > 0)"),
        ("min_cost", "float", "", "cost of the cheapest sample"),
        ("solve_ms", "float", "ms", "time the controller took for the tick"),
        ("events", "string", "", "controller events of the tick, separated by ';'"),
    ]
)
PATTERN_COLUMNS = column_docs(
    [
        ("cost_<term>", "float", "", "sample-weighted average of cost term <term> (one column per term the run had)"),
        ("plan_x_<k>", "float", "m", "x of the chosen plan's state k (k = 0 is the tick's state)"),
        ("plan_y_<k>", "float", "m", "y of the chosen plan's state k"),
        ("plan_yaw_<k>", "float", "rad", "heading of the chosen plan's state k"),
        ("rollout_cost_<n>", "float", "", "cost of the n-th cheapest sample (n = 0 cheapest)"),
    ]
)
INTERNALS_COLUMNS: tuple[ColumnDoc, ...] = FIXED_COLUMNS + PATTERN_COLUMNS


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def internals_table(ticks: Sequence[tuple[float, Debug]]) -> pa.Table:
    """The table of ``(trial time, Debug)`` ticks, in their order; columns as ``INTERNALS_COLUMNS``."""
    terms = sorted({name for _, d in ticks for name in d.cost_breakdown})
    states = max((len(d.plan) for _, d in ticks), default=0)
    rollouts = max((len(d.rollout_costs) for _, d in ticks), default=0)
    docs = FIXED_COLUMNS + column_docs(
        [
            *((f"cost_{name}", "float", "", "") for name in terms),
            *((f"plan_{label}_{k}", "float", "", "") for k in range(states) for label in ("x", "y", "yaw")),
            *((f"rollout_cost_{n}", "float", "", "") for n in range(rollouts)),
        ]
    )
    return records_table(docs, (_row(t, d, terms, states, rollouts) for t, d in ticks))


def _row(t: float, d: Debug, terms: list[str], states: int, rollouts: int) -> dict[str, object]:
    row: dict[str, object] = {
        "t": t,
        "strategy": d.strategy,
        "phase": str(d.phase),
        "traversal": d.traversal,
        "g_star": d.g_star,
        "passing_side": d.passing_side,
        "lane": d.lane,
        "min_cost": _number(d.rollout_costs[0]) if len(d.rollout_costs) else None,
        "solve_ms": _number(d.solve_ms),
        "events": ";".join(d.events),
    }
    for k in range(MAX_INTENTS):
        known = k < len(d.intent_names)
        row[f"intent_{k}"] = d.intent_names[k] if known else None
        row[f"intent_{k}_x"] = _number(d.intents[k][0]) if known and k < len(d.intents) else None
        row[f"intent_{k}_y"] = _number(d.intents[k][1]) if known and k < len(d.intents) else None
        row[f"belief_{k}"] = _number(d.belief[k]) if known and k < len(d.belief) else None
    for name in terms:
        value = d.cost_breakdown.get(name)
        row[f"cost_{name}"] = None if value is None else _number(value)
    for k in range(states):
        have = k < len(d.plan)
        for axis, label in enumerate(("x", "y", "yaw")):
            row[f"plan_{label}_{k}"] = _number(d.plan[k][axis]) if have else None
    for n in range(rollouts):
        row[f"rollout_cost_{n}"] = _number(d.rollout_costs[n]) if n < len(d.rollout_costs) else None
    return row
