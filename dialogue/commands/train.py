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

Every ``--checkpoint-every`` episodes it first writes ``checkpoint.json``, atomically:
the one consistent record of the run (both tables, the curve, both learners' and the
world's random streams, the settings), then the three files from it. ``--resume``
continues a killed run from its checkpoint, and the episodes after it are exactly
those of the uninterrupted run (the three files are rewritten from the checkpoint
first, so a kill between two writes never leaves them disagreeing). A folder that
holds another run is written only with ``--resume`` or ``--force``; one ``train`` per
folder at a time (``--wait`` waits for the other).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from functools import partial
from pathlib import Path

HELP = "train the dialogue and threshold policies with SARSA against the simulated tutor"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--episodes", type=int, default=None,
                        help="training episodes, one pass over the objects each (default: the config's, 5000)")
    parser.add_argument("--seed", type=int, default=None, help="random seed (default: the config's)")
    parser.add_argument("--out", default=None, metavar="DIR", help="output folder (default: policies/)")
    parser.add_argument("--dataset", default=None, metavar="DIR",
                        help="a Washington RGB-D folder (default: the embedded synthetic world)")
    parser.add_argument("--checkpoint-every", type=int, default=100, metavar="N",
                        help="write the checkpoint, the tables and training.csv every N episodes, so a killed run "
                             "keeps its work (default: 100; 0: only at the end)")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="continue the run in --out from its checkpoint (same settings; reproduces the "
                            "uninterrupted run exactly)")
    again.add_argument("--force", action="store_true", help="replace the run that --out holds")
    parser.add_argument("--wait", action="store_true", help="wait for another train writing the same --out")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="worker processes that play each batch of protocol.episode_batch episodes side by side "
                             "(default 1; the tables do not depend on it)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="progress bar (default: only on a terminal)")


def load_training_objects(config, dataset: str | None = None, show_progress: bool | None = None):
    """The protocol's training objects with their learn and test view features (views that
    cannot be read are left out, with one warning line)."""
    from dialogue.envs import WorldObject
    from robotio.cli import warn_skipped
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
    warn_skipped("python -m dialogue train", world.skipped, hint="python -m vision features --strict stops at the first")
    return objects, str(world.root)


CHECKPOINT = "checkpoint.json"
CHECKPOINT_FORMAT = "robot-tutor.training-checkpoint"
RUN_FILES = (CHECKPOINT, "dialogue.json", "threshold.json", "training.csv")
LOCK = ".train.lock"


def check_out(out: Path, resume: bool, force: bool) -> list[str]:
    """Refuse an output that is not a folder, or holds a run, before any work; the run files found."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    for parent in [out, *out.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"--out {out}: {parent} is not a folder")
            import os

            if not os.access(parent, os.W_OK | os.X_OK):
                raise ValueError(f"--out {out}: {parent} is not writable")
            break
    found = [name for name in RUN_FILES if (out / name).exists()] if out.is_dir() else []
    if resume and CHECKPOINT not in found:
        raise ValueError(f"--out {out}: no {CHECKPOINT} to resume from"
                         + (" (the run there was written without one; --force replaces it)" if found else ""))
    if found and not (resume or force):
        raise ValueError(f"--out {out}: holds another training run ({', '.join(found)}); "
                         "--resume continues it, --force replaces it")
    return found


def settings_digest(settings: dict) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:16]


def run(args: argparse.Namespace, config) -> int:
    from robotio.atomic import FormatError, read_versioned_json, remove_leftovers
    from robotio.lock import StoreLock

    episodes = config.protocol.episodes if args.episodes is None else args.episodes
    if episodes < 1:
        raise ValueError("--episodes must be at least 1")
    if args.jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {args.jobs}")
    if args.checkpoint_every < 0:
        raise ValueError("--checkpoint-every must be 0 (only at the end) or a number of episodes")
    seed = config.seed if args.seed is None else args.seed
    out = Path(args.out) if args.out else config.paths.resolve("policies")
    check_out(out, args.resume, args.force)
    out.mkdir(parents=True, exist_ok=True)
    with StoreLock(out / LOCK, f"the policy folder {out}", wait=args.wait):
        remove_leftovers(out)  # temporary files of killed writes (checkpoint or exports)
        found = check_out(out, args.resume, args.force)  # again, now that no other train can write there
        saved = None
        if args.resume:
            try:
                saved = read_versioned_json(out / CHECKPOINT, CHECKPOINT_FORMAT, {1})
            except FormatError as exc:
                raise ValueError(f"cannot resume: {exc}") from None
        elif found:
            print(f"train: --force: replacing the run in {out}", file=sys.stderr)
        return _train(args, config, episodes, seed, out, saved)


def _train(args: argparse.Namespace, config, episodes: int, seed: int, out: Path, saved: dict | None) -> int:
    from dialogue.corpus import load_corpus
    from dialogue.policies import control
    from dialogue.policies.sarsa import QTable, save_q_table
    from dialogue.policies.threshold import THRESHOLD_MDP
    from dialogue.simulator import TutorSimulator
    from dialogue.training import EpisodeSummary, fresh_eyes, train_policies
    from robotio.atomic import atomic_write_text, write_versioned_json

    objects, source = load_training_objects(config, args.dataset, args.progress)
    corpus = load_corpus(config.paths.resolve("corpora"))
    tutor = TutorSimulator.from_config(config, corpus, with_text=False)
    # A new, empty memory per episode, its view-order seed from the episode's seed (a partial:
    # worker processes get it pickled)
    fresh_classifier = partial(fresh_eyes, config)

    classes = sorted({o.label for o in objects})
    settings = {"seed": seed, "instances": [str(o.object_id) for o in objects],
                "classes": classes, "world": source, "corpus_dialogues": len(corpus),
                "config": config.model_dump(mode="json", exclude={"paths", "seed"})}
    digest = settings_digest(settings)
    resume_state, previous_seconds = None, 0.0
    if saved is not None:
        if saved.get("settings_digest") != digest:
            was = saved.get("settings", {})
            diffs = [k for k in settings if was.get(k) != settings[k]]
            raise ValueError(f"cannot resume {out}: the run there was trained with other settings "
                             f"({', '.join(diffs) or 'the configuration'} differ); give the same ones, or --force")
        resume_state = saved["state"]
        previous_seconds = float(saved.get("seconds", 0.0))
        done = int(resume_state["episodes"])
        if done > episodes:
            raise ValueError(f"cannot resume {out}: it has {done} episodes already, more than --episodes {episodes}")
    print(f"train: {len(objects)} instances of {len(classes)} classes from {source}; "
          f"{episodes} episodes, seed {seed}"
          + (f"; resuming after episode {resume_state['episodes']}" if resume_state else ""), file=sys.stderr)
    started = time.perf_counter() - previous_seconds

    def export(state: dict, done: int, seconds: float) -> dict:
        curve = [EpisodeSummary(int(e[0]), float(e[1]), float(e[2]), float(e[3]), int(e[4])) for e in state["curve"]]
        last = curve[-min(len(curve), 100):]
        trained = {
            "episodes": done, "episodes_planned": episodes, "seed": seed,
            "seconds_per_episode": round(seconds / max(done, 1), 4),
            "instances": len(objects), "classes": classes, "bin_size": config.protocol.train_bin_size,
            "repeats": config.protocol.repeats, "world": source, "corpus_dialogues": len(corpus),
            "simulator_order": config.simulator.order, "asr_noise": config.simulator.asr_noise,
            "sarsa": config.sarsa.model_dump(), "costs": config.costs.model_dump(),
            "threshold": config.threshold.model_dump(), "soinn_decision": config.soinn.decision,
            "last_episodes_mean_cost": round(sum(e.cost for e in last) / len(last), 3) if last else None,
            "last_episodes_mean_acc_loc": round(sum(e.accuracy for e in last) / len(last), 4) if last else None,
            "checkpoint": digest,
        }
        save_q_table(out / "dialogue.json", QTable.from_json(state["dialogue"]), control.MDP_NAME,
                     control.STATE_FEATURES, trained)
        save_q_table(out / "threshold.json", QTable.from_json(state["threshold"]), THRESHOLD_MDP,
                     config.threshold.state, trained)  # the state it was trained on: a mismatch is refused on load
        rows = ["episode,cost,mean_acc_loc,final_threshold,trusted"]
        rows += [f"{e.episode},{e.cost:g},{e.accuracy:.4f},{e.final_threshold:.2f},{e.trusted}" for e in curve]
        atomic_write_text(out / "training.csv", "\n".join(rows) + "\n")
        return trained

    def write(result, done: int) -> dict:
        seconds = time.perf_counter() - started
        state = result.state()
        # The commit point: one file, written atomically, holding everything.
        write_versioned_json(out / CHECKPOINT, CHECKPOINT_FORMAT, 1, {
            "episodes": done, "episodes_planned": episodes, "seconds": round(seconds, 3),
            "settings_digest": digest, "settings": settings, "state": state})
        return export(state, done, seconds)

    if resume_state is not None:  # the exports may lag the checkpoint if the kill fell between them
        export(resume_state, int(resume_state["episodes"]), previous_seconds)

    def checkpoint(summary, result) -> None:
        done = summary.episode + 1
        if args.checkpoint_every and done % args.checkpoint_every == 0 and done < episodes:
            write(result, done)

    result = train_policies(objects, fresh_classifier, tutor, config, episodes, seed,
                            on_episode=checkpoint, show_progress=args.progress, resume=resume_state, jobs=args.jobs)
    trained = write(result, episodes)
    print(f"train: {trained['seconds_per_episode']:.3f} s per episode; last {min(episodes, 100)} episodes: "
          f"mean cost {trained['last_episodes_mean_cost']}, mean Acc_loc {trained['last_episodes_mean_acc_loc']}; "
          f"wrote {out}/checkpoint.json, dialogue.json, threshold.json, training.csv", file=sys.stderr)
    return 0
