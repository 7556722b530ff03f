"""The policy comparison of ``simulate --report`` (dialogue.policy_study): objects, regimes, paired tests, claims."""

from __future__ import annotations

import numpy as np

from dialogue.policy_study import DialogueRecord, draw_objects, format_report, regime_of, summarise


def test_objects_are_calibrated_unless_told_otherwise():
    objects = draw_objects([f"c{i}" for i in range(20)], 4000, np.random.default_rng(0))
    high = [o for o in objects if o.confidence > 0.8]
    low = [o for o in objects if o.confidence < 0.2]
    assert np.mean([o.predicted == o.truth for o in high]) > 0.8 > 0.2 > np.mean([o.predicted == o.truth for o in low])
    fixed = draw_objects([f"c{i}" for i in range(20)], 2000, np.random.default_rng(0), right=0.5)
    assert abs(np.mean([o.predicted == o.truth for o in fixed]) - 0.5) < 0.05
    assert [regime_of(c, 0.9) for c in (0.2, 0.5, 0.9, 0.95)] == ["low", "mid", "mid", "high"]


def records(policy, rewards, regimes, wer=0.0, penalty=0.0):
    return [DialogueRecord(policy, wer, regime, r, 10 - r, penalty, 2, True, True, 0, 0, 0, 0)
            for r, regime in zip(rewards, regimes, strict=True)]


def test_claims_name_where_a_policy_is_significantly_below_or_above_the_rules():
    rng = np.random.default_rng(1)
    n = 400
    regimes = ["low"] * (n // 2) + ["mid"] * (n // 2)
    base = rng.normal(5, 2, n)
    # better in the low regime by 1, the same (noise only) in the mid regime, at one error rate;
    # below in both at another, with penalties
    better = base + np.where(np.array(regimes) == "low", 1.0, 0.0) + rng.normal(0, 0.3, n)
    worse = base - 0.5 + rng.normal(0, 0.3, n)
    summary = summarise(records("rules", base, regimes) + records("learned", better, regimes)
                        + records("rules", base, regimes, wer=0.2)
                        + records("learned", worse, regimes, wer=0.2, penalty=0.5))
    claim = summary["claims"]["learned"]
    assert "WER 0 low" in claim["above"] and "WER 0 mid" not in claim["above"] + claim["below"]
    assert {"WER 0.2 all", "WER 0.2 low", "WER 0.2 mid"} <= set(claim["below"])
    assert not claim["never_below"] and claim["more_penalty"] == ["WER 0.2"]
    text = format_report(summary)
    assert "learned vs rules: significantly below at WER 0.2 all" in text and "ASR word error rate 0.2" in text


def test_identical_policies_are_never_significantly_different():
    regimes = ["low", "mid"] * 50
    rewards = np.linspace(0, 10, 100)
    summary = summarise(records("rules", rewards, regimes) + records("shipped", rewards, regimes))
    cell = next(c for c in summary["cells"] if c["policy"] == "shipped")
    assert cell["vs_rules"] == {"difference": 0.0, "p": 1.0}
    claim = summary["claims"]["shipped"]
    assert claim["never_below"] and claim["penalty_at_most"] and not claim["above"]
