"""Dialogue side speed and fit (issue 6). Prints its figures; the last line is JSON.

* the simulated tutor's fit on held-out corpus dialogues (act-level turn match, perplexity)
  at n-gram orders 1-4, with and without the coherence rules (issue 18), and 5-fold
  cross-validated at the configured order;
* coherence (issue 18): incoherent tutor and learner turns by the independent referee
  (:mod:`dialogue.coherence`) in 10,000 simulated dialogues with the shipped learner and with a
  learner that picks any possible action, for the coherent tutor and the plain n-gram; and the
  distinct tutor act sequences per 1000 of them (diversity);
* act-level dialogues per second in the dialogue-control MDP (SARSA learning, and Monte-Carlo
  policy iteration, the shipped table's learner);
* text turns per second through the full ``turn`` (NLU, state, policy, NLG);
* seconds per training episode of the joint training with the real LB-SOINN classifier on
  synthetic 1280-d features (48 instances of 10 classes, 60 learn / 30 test views, met twice).

Run: .venv/bin/python benchmarks/dialogue.py
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from dialogue.config import Config  # noqa: E402
from dialogue.corpus import load_corpus  # noqa: E402
from dialogue.envs import DialogueEnv, WorldObject  # noqa: E402
from dialogue.manager import load_manager  # noqa: E402
from dialogue.monte_carlo import monte_carlo_policy_iteration  # noqa: E402
from dialogue.perception import Perception  # noqa: E402
from dialogue.policies.control import ACTIONS, action_mask  # noqa: E402
from dialogue.policy_study import diversity, draw_objects, play  # noqa: E402
from dialogue.simulator import NgramTutor, TutorSimulator, fit_report, held_out_split  # noqa: E402
from dialogue.state import start_object  # noqa: E402
from dialogue.training import train_dialogue_policy, train_policies  # noqa: E402
from vision.classifier import ObjectClassifier  # noqa: E402


class AnyAction:
    """A learner that picks any possible action: it walks the tutor into every corner."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def choose(self, state):
        legal = np.flatnonzero(action_mask(state))
        return ACTIONS[int(legal[int(self.rng.integers(len(legal)))])]


def coherence_figures(config: Config, corpus, n: int) -> dict:
    """Referee counts and diversity in ``n`` simulated dialogues per (tutor, learner)."""
    figures = {}
    values = sorted(corpus.values("obj"))
    objects = draw_objects(values, n, np.random.default_rng(1))
    shipped = load_manager(config, with_language=False).policy
    for tutor_name, coherent in (("coherent", True), ("unconstrained", False)):
        tutor = TutorSimulator(NgramTutor.fit(corpus.dialogues, config.simulator.order, config.dialogue.attributes,
                                              coherent=coherent))
        for learner_name, learner in (("shipped", shipped), ("any_action", AnyAction(0))):
            started = time.perf_counter()
            records = play(learner_name, learner, tutor, objects, config)
            seconds = time.perf_counter() - started
            row = {"dialogues": n, "tutor_turns_incoherent": sum(r.tutor_incoherent for r in records),
                   "learner_turns_incoherent": sum(r.learner_incoherent for r in records),
                   "distinct_tutor_sequences_per_1000": diversity(records),
                   "dialogues_per_s": round(n / seconds, 1)}
            figures[f"coherence_{tutor_name}_tutor_{learner_name}_learner"] = row
            print(f"{tutor_name} tutor, {learner_name} learner: {row}")
    return figures


def main() -> dict:
    config = Config()
    corpus = load_corpus()
    figures: dict = {}
    obj_only = [d for d in corpus.dialogues if all(set(a.attributes) <= {"obj"} for t in d.turns for a in t.acts)]
    train, test = held_out_split(obj_only, config.simulator.held_out)
    for order in (1, 2, 3, 4):
        for coherent in (True, False):
            report = NgramTutor.fit(train, order, coherent=coherent).evaluate(test)
            name = f"simulator_order{order}" + ("" if coherent else "_unconstrained")
            figures[name] = report.as_dict()
            print(f"simulator order {order} {'coherent' if coherent else 'unconstrained'}: {report.as_dict()}")
    fit = fit_report(corpus.dialogues, config.simulator.order, config.dialogue.attributes, config.simulator.held_out)
    figures["simulator_cross_validated"] = fit["cross_validated"]
    print(f"simulator order {config.simulator.order}, 5-fold cross-validated: {fit['cross_validated']}")
    figures.update(coherence_figures(config, corpus, n=10_000))

    values = sorted(corpus.values("obj"))

    def draw(rng):
        truth = values[int(rng.integers(len(values)))]
        confidence = float(rng.random())
        label = truth if rng.random() < confidence else values[int(rng.integers(len(values)))]
        return start_object("o", Perception(label, confidence), 1.0), {"obj": truth}

    tutor = TutorSimulator(NgramTutor.fit(corpus.dialogues, config.simulator.order, config.dialogue.attributes))
    env = DialogueEnv(tutor, config, draw, seed=0)
    n = 5000
    started = time.perf_counter()
    train_dialogue_policy(env, n, config, seed=0)
    figures["sarsa_dialogues_per_s"] = round(n / (time.perf_counter() - started), 1)
    print(f"SARSA act-level dialogues per second: {figures['sarsa_dialogues_per_s']}")
    started = time.perf_counter()
    # the shipped learner's settings (train-dialogue's defaults); the first round plays at random
    monte_carlo_policy_iteration(env, 3, n // 3, seed=0, caution=1.0, min_samples=20, explore_rare=0.5)
    figures["monte_carlo_dialogues_per_s"] = round(n / (time.perf_counter() - started), 1)
    print(f"Monte-Carlo policy iteration act-level dialogues per second: {figures['monte_carlo_dialogues_per_s']}")

    manager = load_manager(config)
    state = manager.open(start_object("o", Perception("lemon", 0.7), 1.0)).state
    utterances = ["no, it's a lime", "what is this?", "yes", "it is a coffee mug", "good job"]
    started = time.perf_counter()
    for i in range(500):
        manager.turn(state, utterances[i % len(utterances)])
    figures["text_turns_per_s"] = round(500 / (time.perf_counter() - started), 1)
    print(f"text turns per second (NLU + state + policy + NLG): {figures['text_turns_per_s']}")

    rng = np.random.default_rng(0)
    means = np.abs(rng.normal(size=(10, 1280))).astype(np.float32)
    world = []
    for i in range(48):
        centre = means[i % 10] + 0.3 * np.abs(rng.normal(size=1280))
        world.append(WorldObject(f"c{i % 10}_{i}", f"c{i % 10}",
                                 (centre + 0.4 * rng.normal(size=(60, 1280))).astype(np.float32),
                                 (centre + 0.4 * rng.normal(size=(30, 1280))).astype(np.float32)))
    episodes = 3
    started = time.perf_counter()
    result = train_policies(world, lambda seed: ObjectClassifier(config.soinn, seed=seed), tutor, config, episodes, seed=0)
    figures["seconds_per_training_episode"] = round((time.perf_counter() - started) / episodes, 3)
    figures["training_episode_cost"] = result.episodes[-1].cost
    print(f"joint training, real LB-SOINN on synthetic features: "
          f"{figures['seconds_per_training_episode']} s per episode")
    return figures


if __name__ == "__main__":
    print(json.dumps(main()))
