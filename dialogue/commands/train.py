"""``train``: learn both policies against the simulated tutor, on the world's cached features.

The paper's protocol (section 5): 48 instances of 10 classes drawn from the
world, bins of 8, every instance met twice (reshuffled) per episode, each
episode from an empty LB-SOINN. The classifier is the real one
(:class:`vision.eyes.Eyes`, the robot's own eyes) over the real CNN features of the
embedded world (or of a Washington RGB-D folder, ``--dataset``); features are
computed once and cached, but every classification and every learning step
happens during training, so the classifier learns only what the tutor taught.

Writes ``dialogue.json`` and ``threshold.json`` (Q-tables, see
``policies/README.md``) and ``training.csv`` (one row per episode) to ``--out``.
"""

from __future__ import annotations

import argparse
import sys
import time

HELP = "train the dialogue and threshold policies with SARSA against the simulated tutor"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--episodes", type=int, default=None,
                        help="training episodes, one pass over the objects each (default: the config's, 5000)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (default: policies/)")
    parser.add_argument("--dataset", default=None, metavar="DIR",
                        help="a Washington RGB-D folder (default: the embedded synthetic world)")
    parser.add_argument("--checkpoint-every", type=int, default=100, metavar="N",
                        help="write the tables and training.csv every N episodes, so a killed run keeps "
                             "its work (default: 100; 0: only at the end)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bar (default: only on a terminal)")


def load_training_objects(config, dataset: str | None = None, show_progress: bool | None = None):
    """The protocol's training objects with their learn and test view features."""
    from dialogue.envs import WorldObject
    from vision.datasets import RGBDDataset, default_world, protocol_instances

    if dataset is None:
        world = default_world(config.dataset, config.features, data=config.paths.resolve("data"),
                              cache=config.paths.resolve("cache"), show_progress=show_progress)
    else:
        world = RGBDDataset(dataset, config.dataset, config.features, cache=config.paths.resolve("cache"))
    p = config.protocol
    train, _ = protocol_instances(world, p.train_classes, p.train_instances, p.test_classes,
                                  p.test_instances, seed=config.seed)
    world.compute_features(train, show_progress=show_progress)
    objects = []
    for instance in train:
        features = world.features(instance)
        objects.append(WorldObject(instance, world.category_of(instance), features.learn, features.test))
    return objects, str(world.root)


def run(args: argparse.Namespace, config) -> int:
    from pathlib import Path

    from dialogue.corpus import load_corpus
    from dialogue.policies import control
    from dialogue.policies.sarsa import save_q_table
    from dialogue.policies.threshold import THRESHOLD_MDP
    from dialogue.simulator import TutorSimulator
    from dialogue.training import fresh_eyes, train_policies
    from robotio.atomic import atomic_write_text

    episodes = config.protocol.episodes if args.episodes is None else args.episodes
    if episodes < 1:
        raise ValueError("--episodes must be at least 1")
    seed = config.seed if args.seed is None else args.seed
    out = Path(args.out) if args.out else config.paths.resolve("policies")

    objects, source = load_training_objects(config, args.dataset, args.progress)
    corpus = load_corpus(config.paths.resolve("corpora"))
    tutor = TutorSimulator.from_config(config, corpus, with_text=False)
    def fresh_classifier(episode_seed: int):
        # A new, empty memory per episode; its view-order seed comes from the episode's seed.
        return fresh_eyes(config, episode_seed)

    classes = sorted({o.label for o in objects})
    print(f"train: {len(objects)} instances of {len(classes)} classes from {source}; "
          f"{episodes} episodes, seed {seed}", file=sys.stderr)
    started = time.perf_counter()

    def write(result, done: int) -> dict:
        seconds = time.perf_counter() - started
        last = result.episodes[-min(len(result.episodes), 100):]
        trained = {
            "episodes": done, "episodes_planned": episodes, "seed": seed,
            "seconds_per_episode": round(seconds / done, 4),
            "instances": len(objects), "classes": classes, "bin_size": config.protocol.train_bin_size,
            "repeats": config.protocol.repeats, "world": source, "corpus_dialogues": len(corpus),
            "simulator_order": config.simulator.order, "asr_noise": config.simulator.asr_noise,
            "sarsa": config.sarsa.model_dump(), "costs": config.costs.model_dump(),
            "threshold": config.threshold.model_dump(), "soinn_decision": config.soinn.decision,
            "last_episodes_mean_cost": round(sum(e.cost for e in last) / len(last), 3),
            "last_episodes_mean_acc_loc": round(sum(e.accuracy for e in last) / len(last), 4),
        }
        save_q_table(out / "dialogue.json", result.dialogue, control.MDP_NAME, control.STATE_FEATURES, trained)
        save_q_table(out / "threshold.json", result.threshold, THRESHOLD_MDP, config.threshold.state, trained)
        rows = ["episode,cost,mean_acc_loc,final_threshold,trusted"]
        rows += [f"{e.episode},{e.cost:g},{e.accuracy:.4f},{e.final_threshold:.2f},{e.trusted}"
                 for e in result.episodes]
        atomic_write_text(out / "training.csv", "\n".join(rows) + "\n")
        return trained

    def checkpoint(summary, result) -> None:
        done = summary.episode + 1
        if args.checkpoint_every and done % args.checkpoint_every == 0 and done < episodes:
            write(result, done)

    result = train_policies(objects, fresh_classifier, tutor, config, episodes, seed,
                            on_episode=checkpoint, show_progress=args.progress)
    trained = write(result, episodes)
    print(f"train: {trained['seconds_per_episode']:.3f} s per episode; last {min(episodes, 100)} episodes: "
          f"mean cost {trained['last_episodes_mean_cost']}, mean Acc_loc {trained['last_episodes_mean_acc_loc']}; "
          f"wrote {out}/dialogue.json, threshold.json, training.csv", file=sys.stderr)
    return 0
