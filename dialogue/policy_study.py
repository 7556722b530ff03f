"""Dialogue policies compared in simulated dialogues (issue 18): the learned policy alone, the rules, the shipped one.

Every policy meets the same objects in the same order, and the tutor's random stream of
the i-th dialogue is the same for every policy, so the differences are the policies': the
tests are paired over objects (``scipy.stats.ttest_rel``). Objects are drawn as the
experiment's dialogue phase draws them: the truth uniform over the corpus's labels, the
object confidence uniform in [0, 1), the prediction right with probability equal to its
confidence (a calibrated classifier), else another label. A dialogue is played by the
robot's own engine (:func:`dialogue.robot.converse`) against the coherent n-gram tutor,
with simulated ASR noise at each word error rate asked for, and is checked by the
independent referee (:mod:`dialogue.coherence`).

Confidence regimes: ``low`` below ``dialogue.unconfident_below`` (0.5; cStatus 0), ``mid``
from there to the threshold (cStatus 1), ``high`` above it (cStatus 2: trusted, no dialogue).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from dialogue.config import Config

__all__ = [
    "REGIMES", "DialogueRecord", "SimObject", "compare_policies", "diversity", "draw_objects", "format_report",
    "object_source", "play", "records_as_json", "regime_of", "summarise",
]

REGIMES = ("low", "mid", "high")


@dataclass(frozen=True)
class SimObject:
    """One simulated object: what it is, what the classifier says, how sure it is."""

    truth: str
    predicted: str
    confidence: float


def draw_objects(values: Sequence[str], n: int, rng: np.random.Generator, right: float | None = None) -> list[SimObject]:
    """``n`` objects; the prediction is right with probability ``right``, or (None) its confidence."""
    if len(values) < 2:
        raise ValueError("need at least two labels to draw objects with wrong predictions")
    objects = []
    for _ in range(n):
        truth = values[int(rng.integers(len(values)))]
        confidence = float(rng.random())
        if rng.random() < (confidence if right is None else right):
            predicted = truth
        else:
            others = [v for v in values if v != truth]
            predicted = others[int(rng.integers(len(others)))]
        objects.append(SimObject(truth, predicted, confidence))
    return objects


def object_source(values: Sequence[str], config: Config, threshold: float = 1.0, right: float | None = None):
    """A :class:`dialogue.envs.DialogueEnv` objects source drawing like :func:`draw_objects`."""
    from dialogue.perception import Perception
    from dialogue.state import start_object

    attribute = config.dialogue.attributes[0]

    def draw(rng: np.random.Generator):
        obj = draw_objects(values, 1, rng, right)[0]
        state = start_object("o", Perception(obj.predicted, obj.confidence), threshold,
                             config.dialogue.unconfident_below, attribute)
        return state, {attribute: obj.truth}

    return draw


def regime_of(confidence: float, threshold: float, unconfident_below: float = 0.5) -> str:
    """``low`` / ``mid`` / ``high``: the cStatus 0 / 1 / 2 of the object's confidence."""
    if confidence > threshold:
        return "high"
    return "mid" if confidence >= unconfident_below else "low"


@dataclass(frozen=True)
class DialogueRecord:
    """One simulated dialogue's outcome."""

    policy: str
    wer: float
    regime: str
    reward: float  # R_glob = 10 (label settled) - Cost - Penal; 0 for a trusted object
    cost: float
    penalty: float
    learner_turns: int
    settled: bool  # the dialogue ended with a label (or the object was trusted)
    correct: bool  # the final label is the truth
    tutor_incoherent: int  # tutor turns the referee finds incoherent
    learner_incoherent: int  # learner turns the referee finds incoherent
    rule_turns: int  # learner turns decided by the rules inside a learned policy (its fallback)
    untrained_turns: int  # learner turns of a learned policy alone in states it never tried
    tutor_acts: tuple[str, ...] = ()  # the tutor's turns, values marked right (+) or wrong (-)


class _Counting:
    """A policy wrapper that counts who decided each turn (for a learned policy with ``decide``)."""

    def __init__(self, policy):
        self.policy = policy
        self.sources: list[str] = []

    def choose(self, state):
        if hasattr(self.policy, "decide"):
            action, source = self.policy.decide(state)
        else:
            action, source = self.policy.choose(state), "rules"
        self.sources.append(source)
        return action


def play(name: str, policy, tutor, objects: Sequence[SimObject], config: Config, *, wer: float = 0.0,
         threshold: float | None = None, seed: int = 0) -> list[DialogueRecord]:
    """One dialogue per object between ``policy`` (``choose(state)``) and ``tutor``; the i-th
    dialogue's tutor draws from the stream ``(seed, i)`` whatever the policy."""
    from dialogue.coherence import check_dialogue
    from dialogue.manager import DialogueManager
    from dialogue.perception import Perception
    from dialogue.robot import Robot, converse
    from dialogue.simulator import delexicalise

    attribute = config.dialogue.attributes[0]
    threshold = config.threshold.initial if threshold is None else threshold
    counting = _Counting(policy)
    robot = Robot(DialogueManager(counting, config), None, None, config, seed=seed)
    records = []
    for i, obj in enumerate(objects):
        robot.threshold = threshold
        counting.sources = []
        truth = {attribute: obj.truth}
        talk = converse(robot, tutor, truth, np.random.default_rng([seed, i]),
                        perception=Perception(obj.predicted, obj.confidence), object_id=f"sim-{i}")
        state = talk.state
        found = check_dialogue(talk.exchanges, truth, attribute)
        tokens = delexicalise(talk.exchanges, truth)
        learner_turns = sum(ex.speaker == "L" for ex in talk.exchanges)
        records.append(DialogueRecord(
            name, wer, regime_of(obj.confidence, threshold, config.dialogue.unconfident_below), float(talk.reward),
            float(state.cost), float(state.penalty), learner_turns, bool(state.finished),
            state.final_label == obj.truth, len(found.tutor), len(found.learner),
            counting.sources.count("rules") if hasattr(policy, "decide") else 0,
            counting.sources.count("untrained"), tuple(t for t in tokens if t.startswith("T:"))))
    return records


def diversity(records: Sequence[DialogueRecord], per: int = 1000) -> float:
    """Distinct tutor act sequences per ``per`` dialogues (the mean over full blocks of ``per``)."""
    blocks = [records[i:i + per] for i in range(0, len(records) - per + 1, per)] or [records]
    return float(np.mean([len({r.tutor_acts for r in block}) * per / len(block) for block in blocks]))


# ----------------------------------------------------------------------------- the comparison


def compare_policies(policies: Mapping[str, object], make_tutor: Callable[[float], object], values: Sequence[str],
                     config: Config, *, dialogues: int = 2000, wers: Sequence[float] = (0.0, 0.1, 0.2, 0.3),
                     threshold: float | None = None, seed: int = 0, right: float | None = None,
                     on_cell: Callable[[str, float], None] | None = None) -> list[DialogueRecord]:
    """Every policy at every word error rate on the same ``dialogues`` objects."""
    objects = draw_objects(values, dialogues, np.random.default_rng([seed, 1]), right)
    records: list[DialogueRecord] = []
    for wer in wers:
        tutor = make_tutor(wer)
        for name, policy in policies.items():
            records.extend(play(name, policy, tutor, objects, config, wer=wer, threshold=threshold, seed=seed))
            if on_cell is not None:
                on_cell(name, wer)
    return records


def _mean_ci(values: np.ndarray) -> tuple[float, float]:
    from dialogue.significance import mean_ci

    return mean_ci(values) if values.size else (math.nan, 0.0)


def _paired(x: np.ndarray, y: np.ndarray) -> dict:
    """Paired t-test of ``x - y`` (None where undefined: fewer than two pairs, or no difference at all)."""
    from scipy import stats

    diff = x - y
    if diff.size < 2:
        return {"difference": float(diff.mean()) if diff.size else None, "p": None}
    if np.all(diff == diff[0]):  # no spread: identical (p 1), or a constant shift (no t-test)
        return {"difference": float(diff[0]), "p": 1.0 if diff[0] == 0 else None}
    test = stats.ttest_rel(x, y)
    return {"difference": float(diff.mean()), "t": float(test.statistic), "p": float(test.pvalue)}


def summarise(records: Sequence[DialogueRecord], baseline: str = "rules") -> dict:
    """Per word error rate and policy: the figures, per regime, and paired tests against ``baseline``."""
    out: dict = {"baseline": baseline, "cells": []}
    wers = sorted({r.wer for r in records})
    names = list(dict.fromkeys(r.policy for r in records))
    for wer in wers:
        base = [r for r in records if r.wer == wer and r.policy == baseline]
        for name in names:
            mine = [r for r in records if r.wer == wer and r.policy == name]
            if not mine:
                continue
            reward = np.array([r.reward for r in mine])
            mean, half = _mean_ci(reward)
            cell = {
                "wer": wer, "policy": name, "dialogues": len(mine), "r_glob": mean, "r_glob_ci": half,
                "cost": float(np.mean([r.cost for r in mine])), "penalty": float(np.mean([r.penalty for r in mine])),
                "penalised": float(np.mean([r.penalty > 0 for r in mine])),
                "learner_turns": float(np.mean([r.learner_turns for r in mine])),
                "wrong_label": float(np.mean([not r.correct for r in mine])),
                "unsettled": float(np.mean([not r.settled for r in mine])),
                "tutor_incoherent": int(sum(r.tutor_incoherent for r in mine)),
                "learner_incoherent": int(sum(r.learner_incoherent for r in mine)),
                "rule_turns": float(sum(r.rule_turns for r in mine) / max(1, sum(r.learner_turns for r in mine))),
                "untrained_turns": int(sum(r.untrained_turns for r in mine)),
                "regimes": {},
            }
            for regime in REGIMES:
                idx = [i for i, r in enumerate(mine) if r.regime == regime]
                if not idx:
                    continue
                values = reward[idx]
                entry = {"dialogues": len(idx), "r_glob": float(values.mean()),
                         "cost": float(np.mean([mine[i].cost for i in idx])),
                         "penalty": float(np.mean([mine[i].penalty for i in idx]))}
                if name != baseline and len(base) == len(mine):
                    entry["vs_" + baseline] = _paired(values, np.array([base[i].reward for i in idx]))
                cell["regimes"][regime] = entry
            if name != baseline and len(base) == len(mine):
                cell["vs_" + baseline] = _paired(reward, np.array([r.reward for r in base]))
            out["cells"].append(cell)
    out["claims"] = _claims(out, baseline)
    return out


def _claims(summary: dict, baseline: str, alpha: float = 0.05) -> dict:
    """Issue 18's targets for each non-baseline policy: never significantly below the baseline (any
    word error rate, any regime with dialogues), penalties at most the baseline's, and where it is
    significantly better."""
    key = "vs_" + baseline
    claims: dict = {}
    penalties = {(c["wer"], c["policy"]): c["penalty"] for c in summary["cells"]}
    for cell in summary["cells"]:
        if key not in cell:
            continue
        claim = claims.setdefault(cell["policy"], {"below": [], "above": [], "more_penalty": []})
        tests = [("all", cell[key])] + [(r, e[key]) for r, e in cell["regimes"].items() if key in e]
        for where, test in tests:
            p, diff = test.get("p"), test.get("difference")
            if p is not None and p < alpha and diff is not None:
                (claim["above"] if diff > 0 else claim["below"]).append(f"WER {cell['wer']:g} {where}")
        if cell["penalty"] > penalties[(cell["wer"], baseline)] + 1e-12:
            claim["more_penalty"].append(f"WER {cell['wer']:g}")
    for claim in claims.values():
        claim["never_below"] = not claim["below"]
        claim["penalty_at_most"] = not claim["more_penalty"]
    return claims


def _p(value: float | None) -> str:
    if value is None:
        return "-"
    return "<1e-4" if value < 1e-4 else f"{value:.4f}"


def format_report(summary: dict, header: Sequence[str] = ()) -> str:
    """The comparison as a text table (one block per word error rate), then the claims."""
    base = summary["baseline"]
    key = "vs_" + base
    lines = list(header)
    cols = (f"{'policy':9s} {'n':>5s} {'R_glob':>13s} {'cost':>6s} {'penal':>6s} {'pen%':>5s} {'turns':>5s} "
            f"{'wrong%':>6s} {'rules%':>6s} {'incoh T/L':>9s}  {'vs ' + base + ': diff':>12s} {'p':>7s}")
    for wer in sorted({c["wer"] for c in summary["cells"]}):
        cells = [c for c in summary["cells"] if c["wer"] == wer]
        lines += ["", f"ASR word error rate {wer:g}", cols]
        for c in cells:
            test = c.get(key, {})
            diff = test.get("difference")
            lines.append(
                f"{c['policy']:9s} {c['dialogues']:5d} {c['r_glob']:7.3f}±{c['r_glob_ci']:5.3f} {c['cost']:6.3f} "
                f"{c['penalty']:6.3f} {100 * c['penalised']:5.1f} {c['learner_turns']:5.2f} "
                f"{100 * c['wrong_label']:6.1f} {100 * c['rule_turns']:6.1f} "
                f"{c['tutor_incoherent']:4d}/{c['learner_incoherent']:<4d}  "
                f"{'' if diff is None else f'{diff:+.3f}':>12s} {_p(test.get('p')) if test else '':>7s}")
        lines.append(f"  by confidence ({', '.join(REGIMES)}): R_glob per policy, and the difference from {base} (p)")
        for c in cells:
            parts = []
            for regime in REGIMES:
                e = c["regimes"].get(regime)
                if e is None:
                    parts.append(f"{regime}: -")
                    continue
                t = e.get(key)
                vs = f" ({t['difference']:+.3f}, p {_p(t.get('p'))})" if t and t.get("difference") is not None else ""
                parts.append(f"{regime} n={e['dialogues']}: {e['r_glob']:.3f}{vs}")
            lines.append(f"  {c['policy']:9s} " + "; ".join(parts))
    lines.append("")
    for name, claim in summary["claims"].items():
        lines.append(f"{name} vs {base}: " + (
            "never significantly below" if claim["never_below"] else "significantly below at " + ", ".join(claim["below"]))
            + "; " + ("penalties at most " + base + "'s" if claim["penalty_at_most"]
                      else "more penalties at " + ", ".join(claim["more_penalty"]))
            + "; " + ("significantly better at " + ", ".join(claim["above"]) if claim["above"]
                      else "never significantly better"))
    return "\n".join(lines)


def records_as_json(records: Sequence[DialogueRecord]) -> list[dict]:
    return [asdict(r) | {"tutor_acts": list(r.tutor_acts)} for r in records]


# ----------------------------------------------------------------------------- the report (simulate --report)


def policy_report(config: Config, corpus, table: str | None = None, *, dialogues: int = 2000,
                  wers: Sequence[float] = (0.0, 0.1, 0.2, 0.3), seed: int = 0, right: float | None = None,
                  threshold: float | None = None) -> tuple[str, dict]:
    """``simulate --report``: the simulator's fit and diversity, then the three policies compared.

    ``table`` is the learned dialogue Q-table (default: the shipped ``policies/dialogue.json``);
    "shipped" is that table with the configured rules fallback, as the robot loads it.
    """
    import time

    from dialogue.manager import load_manager
    from dialogue.policies.control import load_dialogue_policy
    from dialogue.policies.rules import load_rules
    from dialogue.simulator import NgramTutor, TutorSimulator, fit_report, load_corpus_rules

    folder = config.paths.resolve("policies")
    path = table or folder / "dialogue.json"
    rules = load_rules(folder / "rules.yaml")
    shipped = load_manager(config, path, with_language=False).policy
    learned = load_dialogue_policy(path)  # alone: no fallback; a backed-off table reads its coarser rows
    policies = {"learned": learned, "rules": rules, "shipped": shipped}
    values = sorted(corpus.values(config.dialogue.attributes[0]))
    coherence = load_corpus_rules(config.paths.resolve("corpora"))

    def tutor_at(wer: float, coherent: bool = True):
        cfg = config.model_copy(update={"simulator": config.simulator.model_copy(update={"asr_noise": wer})})
        if coherent:
            return TutorSimulator.from_config(cfg, corpus, with_text=wer > 0)
        plain = TutorSimulator.from_config(cfg, corpus, with_text=wer > 0)
        plain.model = NgramTutor.fit(corpus.dialogues, cfg.simulator.order, cfg.dialogue.attributes, coherent=False)
        return plain

    started = time.perf_counter()
    fit = fit_report(corpus.dialogues, config.simulator.order, config.dialogue.attributes,
                     config.simulator.held_out, rules=coherence)
    objects = draw_objects(values, min(dialogues, 1000), np.random.default_rng([seed, 1]), right)
    spread = {}
    for coherent in (True, False):
        played = play("rules", rules, tutor_at(0.0, coherent), objects, config, threshold=threshold, seed=seed)
        spread["coherent" if coherent else "unconstrained"] = {
            "distinct_tutor_sequences_per_1000": diversity(played),
            "incoherent_tutor_turns": sum(r.tutor_incoherent for r in played), "dialogues": len(played)}
    records = compare_policies(policies, tutor_at, values, config, dialogues=dialogues, wers=wers,
                               threshold=threshold, seed=seed, right=right)
    summary = summarise(records)
    summary["simulator"] = {"fit": fit, "diversity": spread, "burchak_turn_match_on_human_data": 0.78}
    summary["setup"] = {"dialogues": dialogues, "wers": list(wers), "seed": seed, "table": str(path),
                        "right": "= confidence" if right is None else right,
                        "threshold": config.threshold.initial if threshold is None else threshold,
                        "seconds": round(time.perf_counter() - started, 1)}
    cv = fit.get("cross_validated", {})
    header = [
        f"simulated tutor: held-out turn match {fit['turn_match']:.4f}, perplexity {fit['perplexity']:.3f} "
        f"({fit['dialogues']} dialogues, {fit['turns']} tutor turns); {cv.get('folds', 0)}-fold cross-validated "
        f"turn match {cv.get('turn_match', float('nan')):.4f}, perplexity {cv.get('perplexity', float('nan')):.3f} "
        f"(BURCHAK's n-gram tutor: 0.78 on human data)",
        "diversity (rules learner, ASR off): " + "; ".join(
            f"{name} tutor {d['distinct_tutor_sequences_per_1000']:.0f} distinct tutor act sequences per 1000 "
            f"dialogues, {d['incoherent_tutor_turns']} incoherent tutor turns in {d['dialogues']}"
            for name, d in spread.items()),
        f"policies: learned = {path} alone (no rules fallback); rules = {folder / 'rules.yaml'}; shipped = the "
        f"table as the robot loads it ("
        + (f"backed off, rows deciding from {learned.backoff} returns per action: the rules decide only where "
           "training saw nothing" if learned.backoff is not None else
           f"rules fallback: min_visits {config.dialogue.min_visits}, min_advantage {config.dialogue.min_advantage}")
        + f"). {dialogues} objects per cell, the same for every policy; prediction "
        f"right with probability {'= its confidence' if right is None else right}; threshold "
        f"{summary['setup']['threshold']:.2f}. R_glob ± 95% CI; pen% = dialogues penalised; turns = learner turns; "
        f"wrong% = final label not the truth; rules% = learner turns the rules decided; incoh T/L = turns the "
        f"referee (dialogue.coherence) finds incoherent; diff and p: paired t-test against the rules.",
    ]
    return format_report(summary, header), summary
