"""The n-gram simulated tutor: fit on held-out dialogues, act frequencies, truthfulness, ASR noise."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

from dialogue.acts import parse_acts
from dialogue.corpus import load_corpus
from dialogue.simulator import (
    END,
    NgramTutor,
    TutorSimulator,
    asr_corrupt,
    delexicalise,
    held_out_split,
)
from dialogue.state import HistoryTurn

CORPUS = load_corpus()
OBJ_ONLY = [d for d in CORPUS.dialogues if all(set(a.attributes) <= {"obj"} for t in d.turns for a in t.acts)]

#: Stated tolerance: total variation distance between the corpus's distribution of tutor
#: act names and the simulator's, at every tutor turn of the corpus with the dialogue so
#: far replayed (and given that the tutor speaks: the end-of-dialogue token is no turn).
ACT_FREQUENCY_TOLERANCE = 0.02
#: On held-out dialogues the corpus's own flows differ from those trained on (a fifth of
#: the corpus, drawn by id hash), so the tolerance is looser: 0.07 measured, 0.1 allowed.
HELD_OUT_TOLERANCE = 0.1


def act_frequency_distance(model: NgramTutor, dialogues, rng=None) -> float:
    """TV distance of act-name frequencies; exact expectation, or one sample per turn with ``rng``."""
    real, simulated = Counter(), Counter()
    for d in dialogues:
        for i, turn in enumerate(d.turns):
            if turn.speaker != "T":
                continue
            real.update(a.name for a in turn.acts)
            dist = model.distribution(delexicalise(d.turns[:i], d.truth))
            speaks = {t: p for t, p in dist.items() if t.startswith("T:") and not t.startswith("T:<") and t != END}
            if rng is not None:
                tokens = list(speaks)
                weights = np.array(list(speaks.values()))
                speaks = {tokens[int(rng.choice(len(tokens), p=weights / weights.sum()))]: 1.0}
            total = sum(speaks.values())
            for token, p in speaks.items():
                for act in model.realise_token(token, d.turns[:i], d.truth):
                    simulated[act.name] += p / total
    names = set(real) | set(simulated)
    r, s = sum(real.values()), sum(simulated.values())
    return 0.5 * sum(abs(real[n] / r - simulated[n] / s) for n in names)


def test_simulated_tutor_reproduces_corpus_act_frequencies():
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    assert act_frequency_distance(model, OBJ_ONLY) < ACT_FREQUENCY_TOLERANCE
    assert act_frequency_distance(model, OBJ_ONLY, np.random.default_rng(0)) < ACT_FREQUENCY_TOLERANCE * 2
    train, test = held_out_split(OBJ_ONLY, 0.2)
    assert act_frequency_distance(NgramTutor.fit(train, order=3), test) < HELD_OUT_TOLERANCE


def test_fit_on_held_out_dialogues_beats_a_unigram():
    train, test = held_out_split(OBJ_ONLY, 0.3)
    assert train and test
    trigram = NgramTutor.fit(train, order=3).evaluate(test)
    unigram = NgramTutor.fit(train, order=1).evaluate(test)
    assert trigram.turns == unigram.turns > 0
    assert trigram.perplexity < unigram.perplexity
    assert trigram.turn_match > unigram.turn_match
    assert 0 < trigram.turn_match <= 1 and np.isfinite(trigram.perplexity)


def test_the_simulator_knows_the_true_label():
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    rng = np.random.default_rng(1)
    history = [HistoryTurn("L", parse_acts("polar(obj=lemon)"))]
    for _ in range(200):
        acts = model.respond(history, {"obj": "lime"}, rng)
        for act in acts:
            if act.name == "inform":
                assert act["obj"] == "lime"
            if act.name == "reject" and act.slots:
                assert act["obj"] == "lemon"  # "it's not a lemon": the learner's wrong guess
            assert act.name != "ack" or not act.slots or act["obj"] == "lime"
    assert model.most_likely(history, {"obj": "lemon"}) == parse_acts("ack()")


@pytest.mark.parametrize("context", [
    "polar(obj=lemon)",
    # an odd dialogue the corpus never shows: the n-gram backs off, and smoothing alone
    # would sometimes say "yes" to the wrong guess
    "listen(); greet(); ask(); inform(obj=lime); ask(); ask(); ask(); inform(obj=lime); polar(obj=lemon)",
])
def test_the_tutor_never_confirms_a_wrong_guess_nor_rejects_a_right_one(context):
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    rng = np.random.default_rng(0)
    acts = parse_acts(context)
    speakers = ["L", "T"] * len(acts)
    history = [HistoryTurn(speaker, (act,)) for speaker, act in zip(speakers, acts, strict=False)]
    for _ in range(300):
        said = model.respond(history, {"obj": "lime"}, rng)
        assert not any(a.name == "ack" and a.get("obj") in (None, "lemon") for a in said), said
        said = model.respond(history[:-1] + [HistoryTurn("L", parse_acts("polar(obj=lime)"))], {"obj": "lime"}, rng)
        assert not any(a.name == "reject" and a.get("obj") in (None, "lime") for a in said), said


def test_after_a_question_the_tutor_names_the_object():
    model = NgramTutor.fit(OBJ_ONLY, order=3, attributes=["obj"])
    history = [HistoryTurn("L", parse_acts("ask()"))]
    assert model.most_likely(history, {"obj": "kettle"}) == parse_acts("inform(obj=kettle)")


def test_sampling_is_seeded():
    model = NgramTutor.fit(OBJ_ONLY, order=3)
    history = [HistoryTurn("L", parse_acts("listen()"))]
    draw = lambda seed: [model.respond(history, {"obj": "pear"}, rng) for rng in [np.random.default_rng(seed)] for _ in range(20)]  # noqa: E731
    assert draw(7) == draw(7)


def test_attribute_filter_and_empty_corpus():
    model = NgramTutor.fit(CORPUS.dialogues, order=2, attributes=["obj"])
    assert all("color" not in token and "shape" not in token for token in model.vocabulary)
    with pytest.raises(ValueError, match="no corpus dialogue"):
        NgramTutor.fit([], order=2)


def test_asr_noise_rate_is_what_was_asked():
    rng = np.random.default_rng(0)
    words = ("this is a red apple " * 400).split()
    heard = asr_corrupt(" ".join(words), 0.2, rng, ["pear"], deletion_share=0.0).split()
    assert len(heard) == len(words)
    assert sum(a != b for a, b in zip(words, heard, strict=True)) / len(words) == pytest.approx(0.2, abs=0.03)
    deleted = asr_corrupt(" ".join(words), 0.2, rng, ["pear"], deletion_share=1.0).split()
    assert len(deleted) / len(words) == pytest.approx(0.8, abs=0.03)


def test_noisy_tutor_is_heard_through_the_nlu_and_charged_for_what_it_said():
    from dialogue.config import Config, SimulatorConfig

    config = Config(simulator=SimulatorConfig(asr_noise=0.4))
    noisy = TutorSimulator.from_config(config, CORPUS)
    rng = np.random.default_rng(2)
    history = [HistoryTurn("L", parse_acts("ask()"))]
    differ = 0
    for _ in range(60):
        meant, text, heard = noisy.respond(history, {"obj": "coffee_mug"}, rng)
        assert text and meant
        differ += heard != meant
    assert 5 < differ < 60  # recognition errors change what is understood, not always
    clean = TutorSimulator.from_config(Config(), CORPUS)
    meant, text, heard = clean.respond(history, {"obj": "coffee_mug"}, rng)
    assert heard == meant and text
    with pytest.raises(ValueError, match="needs the tutor templates"):
        TutorSimulator(NgramTutor.fit(OBJ_ONLY), asr_noise=0.1)


def test_simulate_command(tmp_path, capsys):
    import json

    from dialogue.__main__ import main

    out = tmp_path / "talks.jsonl"
    assert main(["simulate", "-n", "3", "--seed", "1", "--jsonl", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.count("== dialogue") == 3 and "L: " in printed and "T: " in printed
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(records) == 3 and all(r["turns"] and r["turns"][0]["speaker"] == "L" for r in records)
    assert all(r["label"] in (None, r["truth"]) for r in records)  # the tutor teaches the truth
    assert main(["simulate", "--fit"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["turns"] > 0 and 0 < fit["turn_match"] <= 1 and fit["perplexity"] > 1
    assert main(["simulate", "--confidence", "1.5"]) == 2
    assert main(["simulate", "--acts-only", "-n", "1", "--policy", "rules", "--confidence", "0.2"]) == 0
    assert "ask()" in capsys.readouterr().out


@pytest.mark.slow  # ~10 s: 240 dialogues, the simulator's 5-fold fit
def test_simulate_report_compares_the_policies(tmp_path, capsys):
    import json

    from dialogue.__main__ import main

    out = tmp_path / "report.json"
    assert main(["simulate", "--report", "-n", "40", "--wer", "0,0.3", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "ASR word error rate 0.3" in text and "learned vs rules:" in text and "by confidence" in text
    summary = json.loads(out.read_text())
    cells = {(c["wer"], c["policy"]): c for c in summary["cells"]}
    assert set(cells) == {(w, p) for w in (0.0, 0.3) for p in ("learned", "rules", "shipped")}
    assert all(c["dialogues"] == 40 and c["tutor_incoherent"] == 0 for c in cells.values())
    assert cells[(0.0, "learned")]["rule_turns"] == 0  # alone: the rules never decide
    assert "p" in cells[(0.3, "learned")]["vs_rules"]
    assert summary["simulator"]["fit"]["cross_validated"]["turns"] > 500
    with pytest.raises(SystemExit) as refused:  # a word error rate above 1
        main(["simulate", "--report", "--wer", "0,2"])
    assert refused.value.code == 2 and "every word error rate must lie in [0, 1]" in capsys.readouterr().err


def test_train_dialogue_writes_a_policy_the_robot_loads(tmp_path, capsys):
    from dialogue.__main__ import main
    from dialogue.commands.train_dialogue import DEFAULT_TRUST_SAMPLES
    from dialogue.policies.control import load_dialogue_policy

    out = tmp_path / "dialogue.json"
    args = ["train-dialogue", "--dialogues", "300", "--wer", "0,0.2", "--seed", "3", "--out", str(out), "--no-progress",
            "--select", "30"]
    assert main(args) == 0
    policy = load_dialogue_policy(out)
    assert sum(map(policy.table.visits, policy.table.states)) > 300 // 6  # the last of 6 rounds' returns
    assert main(args) == 2 and "exists; --force" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0
    assert load_dialogue_policy(out).table.to_json() == policy.table.to_json()  # same seed, same table
    document = json.loads(out.read_text())  # Monte-Carlo by default: a backed-off table, acted on alone
    assert document["version"] == 2 and document["acting"]["min_samples"] == policy.backoff == DEFAULT_TRUST_SAMPLES
    assert document["trained"]["method"] == "monte-carlo" and any("|*|" in s for s in document["q"])
    held_out = document["trained"]["monte_carlo"]["held_out_return_per_iteration"]  # --select: one score a round
    assert len(held_out) == 6 and held_out[document["trained"]["monte_carlo"]["chosen_iteration"]] == max(held_out)
    assert document["acting"]["backoff"] == ["state", "acts", "each act", "question", "bare"]
    assert main([*args, "--force", "--penalty-weight", "-1"]) == 2 and "--penalty-weight" in capsys.readouterr().err
    assert main([*args, "--force", "--method", "sarsa"]) == 0
    sarsa = json.loads(out.read_text())
    assert sarsa["version"] == 1 and "acting" not in sarsa and load_dialogue_policy(out).backoff is None
