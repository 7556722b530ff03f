"""The paper's experiment (section 5), by one call, on the code the robot runs.

Phases, each written to the output folder as it finishes, so a killed run
continues where it stopped (a finished phase or fold is never recomputed):

1. *world*: the embedded world (or a Washington RGB-D folder), and the CNN
   features of the instances the protocol uses (generated and cached on demand);
2. *training*: both policies learned together with SARSA on 48 instances of 10
   classes, bins of 8 (:func:`dialogue.training.train_policies`), into
   ``policies/`` (or given tables, ``policies=``);
3. *folds*: per fold, a different draw of 143 test instances of 25 classes (minimal
   overlap with training) met twice in a reshuffled order, bins of 9, played by
   the robot (:class:`dialogue.envs.ThresholdEnv`) with FT, RT and RLT on the same
   instances and order; ``folds/fold-NN.json``;
4. *dialogue policies*: the learned policy alone, the hand-written rules alone and
   the shipped combination, each in the same simulated dialogues;
5. *statistics and outputs*: per-bin means and 95% confidence intervals, ANOVA and
   post-hoc paired t-tests (:mod:`dialogue.significance`), ``results.json``, a CSV
   per metric, ``figure5.png`` and ``report.md``.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from dialogue.config import Config
from dialogue.envs import ThresholdEnv, WorldObject, run_threshold_episode
from dialogue.manager import DialogueManager
from dialogue.significance import compare, mean_ci, mean_ci_per_bin
from robotio.atomic import atomic_write_text, read_versioned_json, write_versioned_json
from robotio.progress import progress

__all__ = ["QUICK", "SETTINGS", "Plan", "cpu_model", "quick_config", "run_experiment"]

SETTINGS = ("FT", "RT", "RLT")
FORMAT = "robot-tutor/experiment"
VERSION = 1
#: The paper's figures (section 5) the report compares with.
PAPER = {"anova_cost_p_vs_FT": 4e-14, "anova_cost_p_vs_RT": 0.006}

#: The ``--quick`` preset: a smaller protocol on a smaller world that still shows the direction.
QUICK = {
    "protocol": {"train_classes": 6, "train_instances": 24, "train_bin_size": 6, "episodes": 600,
                 "test_classes": 8, "test_instances": 24, "test_bin_size": 6, "folds": 4},
    "dataset": {"images_per_object": 24},  # 12 learned, 6 classified
    "frames": 8,  # per elevation: 24 views per instance rendered
    "dialogues": 400,
}


def variant_name(variant: tuple[str, ...]) -> str:
    return "RLT+" + "+".join(variant)


def quick_config(config: Config) -> Config:
    """``config`` with the quick preset's protocol and sampling."""
    return config.model_copy(update={
        "protocol": config.protocol.model_copy(update=QUICK["protocol"]),
        "dataset": config.dataset.model_copy(update=QUICK["dataset"]),
    })


@dataclass(frozen=True)
class Plan:
    """What an experiment runs: recorded in ``results.json``, and its digest guards resumption."""

    config: Config
    quick: bool = False
    dataset: str | None = None  # a Washington RGB-D folder; None: the embedded world
    policies: str | None = None  # given tables instead of training
    dialogues: int = 2000  # simulated dialogues per dialogue policy
    variants: tuple[tuple[str, ...], ...] = ()  # extra RLTs: reliability signals added to the threshold state

    @property
    def settings(self) -> tuple[str, ...]:
        """FT, RT, RLT and one ``RLT+signal`` setting per variant."""
        return SETTINGS + tuple(variant_name(v) for v in self.variants)

    def variant_config(self, variant: tuple[str, ...]) -> Config:
        threshold = self.config.threshold.model_copy(update={"state": ("curThreshold", "levelRel", *variant)})
        return self.config.model_copy(update={"threshold": threshold})

    def as_dict(self) -> dict:
        return {"quick": self.quick, "dataset": self.dataset, "policies": self.policies,
                "dialogues": self.dialogues, "seed": self.config.seed, "variants": [list(v) for v in self.variants],
                "protocol": self.config.protocol.model_dump(), "dataset_sampling": self.config.dataset.model_dump(),
                "threshold": self.config.threshold.model_dump(), "sarsa": self.config.sarsa.model_dump(),
                "costs": self.config.costs.model_dump(), "soinn": self.config.soinn.model_dump(),
                "features": self.config.features.model_dump(mode="json"),
                "dialogue": self.config.dialogue.model_dump(mode="json"),
                "simulator": self.config.simulator.model_dump()}

    def digest(self, *parts: str) -> str:
        """A digest of what a phase depends on (the folds do not depend on the fold count)."""
        body = self.as_dict()
        body["protocol"] = {k: v for k, v in body["protocol"].items() if k != "folds"}
        body["dialogues"] = None
        body["variants"] = None  # each variant's own training and play are keyed by its name
        return hashlib.sha256(json.dumps([body, *parts], sort_keys=True, default=str).encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- the world


class _Catalogue:
    """The embedded world's categories and instances, known without generating a file."""

    def __init__(self, world):
        self._world = world
        self.categories = tuple(sorted({world.category_of(n) for n in world.instances}))

    def instances_of(self, category: str) -> tuple[str, ...]:
        return tuple(n for n in self._world.instances if self._world.category_of(n) == category)


def protocol_draws(universe, config: Config) -> tuple[list[str], list[list[str]]]:
    """The training instances and each fold's test instances."""
    from vision.datasets import protocol_instances

    p = config.protocol
    tests = []
    train: list[str] = []
    for fold in range(p.folds):
        train, test = protocol_instances(universe, p.train_classes, p.train_instances, p.test_classes,
                                         p.test_instances, seed=config.seed, fold=fold)
        tests.append(test)
    return train, tests


def open_world(plan: Plan, show_progress: bool | None = None):
    """The dataset the plan runs on, generated only as far as the protocol needs; and the draws."""
    from vision.datasets import RGBDDataset, WorldSpec, ensure_world
    from vision.datasets.synthetic import OnDemandWorld

    config = plan.config
    cache = config.paths.resolve("cache")
    if plan.dataset is not None:
        world = RGBDDataset(plan.dataset, config.dataset, config.features, cache=cache)
        train, tests = protocol_draws(world, config)
        return world, train, tests
    frames = QUICK["frames"] if plan.quick else WorldSpec().frames
    catalogue = OnDemandWorld(WorldSpec(seed=config.dataset.world_seed, frames=frames))
    train, tests = protocol_draws(_Catalogue(catalogue), config)
    categories = None
    if plan.quick:  # only the categories the draws use
        drawn = [*(train if plan.policies is None else []), *(i for t in tests for i in t)]
        needed = {catalogue.category_of(n) for n in drawn}
        categories = tuple(sorted(needed))
    spec = WorldSpec(seed=config.dataset.world_seed, categories=categories, frames=frames)
    root = ensure_world(config.paths.resolve("data"), spec, workers=config.dataset.world_workers or None,
                        show_progress=show_progress)
    return RGBDDataset(root, config.dataset, config.features, cache=cache), train, tests


def world_objects(world, instances: Sequence[str], known: dict[str, WorldObject] | None = None) -> list[WorldObject]:
    """The instances as the robot meets them; ``known`` keeps each one read once (the folds share
    most of their instances, and reading an instance digests its files)."""
    known = {} if known is None else known
    for instance in instances:
        if instance not in known:
            features = world.features(instance)
            known[instance] = WorldObject(instance, world.category_of(instance), features.learn, features.test)
    return [known[instance] for instance in instances]


# ----------------------------------------------------------------------------- phases


def _fresh_eyes(config: Config) -> Callable[[int], Any]:
    from dialogue.training import fresh_eyes

    return partial(fresh_eyes, config)


def train_phase(plan: Plan, out: Path, objects: Sequence[WorldObject], show_progress: bool | None,
                variant: tuple[str, ...] = (), jobs: int = 1) -> Path:
    """Train both policies into ``out/policies`` (a variant: ``out/policies-<signals>``) unless a
    finished training for this plan is there."""
    from dialogue.corpus import load_corpus
    from dialogue.policies import control
    from dialogue.policies.sarsa import save_q_table
    from dialogue.policies.threshold import THRESHOLD_MDP
    from dialogue.simulator import TutorSimulator
    from dialogue.training import train_policies

    config = plan.variant_config(variant) if variant else plan.config
    folder = out / ("policies-" + "-".join(variant) if variant else "policies")
    done = folder / "done.json"
    digest = plan.digest("training", *variant)
    if done.exists() and read_versioned_json(done, FORMAT + "/training", {VERSION}).get("digest") == digest:
        return folder
    corpus = load_corpus(config.paths.resolve("corpora"))
    tutor = TutorSimulator.from_config(config, corpus, with_text=False)
    started = time.perf_counter()
    result = train_policies(objects, _fresh_eyes(config), tutor, config, config.protocol.episodes, config.seed,
                            show_progress=show_progress, jobs=jobs)
    seconds = time.perf_counter() - started
    trained = {"episodes": config.protocol.episodes, "seed": config.seed, "instances": len(objects),
               "seconds_per_episode": round(seconds / config.protocol.episodes, 4), "experiment": digest}
    save_q_table(folder / "dialogue.json", result.dialogue, control.MDP_NAME, control.STATE_FEATURES, trained)
    save_q_table(folder / "threshold.json", result.threshold, THRESHOLD_MDP, config.threshold.state, trained)
    rows = ["episode,cost,mean_acc_loc,final_threshold,trusted"]
    rows += [f"{e.episode},{e.cost:g},{e.accuracy:.4f},{e.final_threshold:.2f},{e.trusted}" for e in result.episodes]
    atomic_write_text(folder / "training.csv", "\n".join(rows) + "\n")
    write_versioned_json(done, FORMAT + "/training", VERSION, {"digest": digest, "seconds": round(seconds, 2)})
    return folder


def training_phase(plan: Plan, out: Path, objects: Sequence[WorldObject], trainings: Sequence[tuple[str, ...]],
                   jobs: int, show_progress: bool | None) -> dict[tuple[str, ...], Path]:
    """Every training the plan needs (``()``: the printed state; else a variant's signals), one after
    another, each playing its batches of episodes in ``jobs`` processes (:mod:`dialogue.actors`)."""
    return {v: train_phase(plan, out, objects, show_progress, v, jobs) for v in trainings}


def _policies(config: Config, folder: Path):
    from dialogue.policies.control import load_dialogue_policy
    from dialogue.policies.rules import load_rules
    from dialogue.policies.threshold import threshold_policy

    rules = load_rules(config.paths.resolve("policies") / "rules.yaml")
    dialogue = load_dialogue_policy(folder / "dialogue.json", rules, min_visits=config.dialogue.min_visits,
                                    min_advantage=config.dialogue.min_advantage)
    return dialogue, rules, {s: threshold_policy(s, config.threshold, folder / "threshold.json") for s in SETTINGS}


def play_fold(config: Config, policies: Path, objects: Sequence[WorldObject], fold: int,
              variants: Sequence[tuple[str, Config, Path]] = ()) -> dict:
    """Every setting on one fold's instances, in the same reshuffled order (the env's seed).

    ``variants``: extra RLT settings ``(name, their config, their policies folder)``.
    """
    from dialogue.corpus import load_corpus
    from dialogue.simulator import TutorSimulator

    tutor = TutorSimulator.from_config(config, load_corpus(config.paths.resolve("corpora")), with_text=False)
    dialogue, _, settings = _policies(config, policies)
    plays = [(name, config, dialogue, policy) for name, policy in settings.items()]
    for name, variant_config, folder in variants:
        variant_dialogue, _, variant_settings = _policies(variant_config, folder)
        plays.append((name, variant_config, variant_dialogue, variant_settings["RLT"]))
    out = {}
    seed = config.seed * 1000 + fold + 1
    for name, cfg, dialogue_policy, policy in plays:
        env = ThresholdEnv(objects, _fresh_eyes(cfg), tutor, DialogueManager(dialogue_policy, cfg), cfg,
                           bin_size=cfg.protocol.test_bin_size)
        bins = run_threshold_episode(env, policy, seed=seed)
        out[name] = [b.as_dict() for b in bins]
    return {"fold": fold, "seed": seed, "instances": [o.object_id for o in objects], "settings": out}


def _worker_init() -> None:
    """A fold worker: one compute thread, since the folds themselves run side by side."""
    from vision._torch import torch

    torch.set_num_threads(1)


def _fold_task(task: tuple) -> dict:
    return play_fold(*task)


def folds_phase(plan: Plan, out: Path, objects_per_fold: Sequence[Sequence[WorldObject]], policies: Path,
                jobs: int, backend: str, show_progress: bool | None,
                variants: Sequence[tuple[str, Config, Path]] = ()) -> list[dict]:
    folder = out / "folds"
    digest = plan.digest("folds", _policies_digest(policies),
                         *(f"{name}:{_policies_digest(path)}" for name, _, path in variants))
    results: dict[int, dict] = {}
    todo = []
    for fold in range(len(objects_per_fold)):
        path = folder / f"fold-{fold:02d}.json"
        if path.exists():
            saved = read_versioned_json(path, FORMAT + "/fold", {VERSION})
            if saved.get("digest") == digest:
                results[fold] = {k: v for k, v in saved.items() if k not in ("format", "version")}
                continue
        todo.append(fold)

    def keep(result: dict) -> None:
        result["digest"] = digest
        write_versioned_json(folder / f"fold-{result['fold']:02d}.json", FORMAT + "/fold", VERSION, result)
        results[result["fold"]] = result

    config = plan.config
    if backend == "ray":
        _ray_folds(config, policies, objects_per_fold, todo, keep, show_progress, variants)
    elif jobs > 1 and len(todo) > 1:
        import multiprocessing

        # spawned, not forked: the parent's compute threads (torch, numba) make fork unsafe
        tasks = [(config, policies, objects_per_fold[f], f, variants) for f in todo]
        with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=multiprocessing.get_context("spawn"),
                                 initializer=_worker_init) as pool:
            for result in progress(pool.map(_fold_task, tasks), total=len(todo), desc="test folds",
                                   unit="fold", enabled=show_progress):
                keep(result)
    else:
        for fold in progress(todo, total=len(todo), desc="test folds", unit="fold", enabled=show_progress):
            keep(play_fold(config, policies, objects_per_fold[fold], fold, variants))
    return [results[f] for f in range(len(objects_per_fold))]


def _ray_folds(config, policies, objects_per_fold, todo, keep, show_progress, variants=()) -> None:
    try:
        import ray
    except ImportError:
        raise ValueError("--backend ray needs the 'ray' extra: pip install -e '.[ray]'") from None
    if not ray.is_initialized():
        ray.init(ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(play_fold)
    handles = [remote.remote(config, policies, objects_per_fold[f], f, variants) for f in todo]
    for handle in progress(handles, total=len(handles), desc="test folds (ray)", unit="fold", enabled=show_progress):
        keep(ray.get(handle))


def _policies_digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for name in ("dialogue.json", "threshold.json"):
        digest.update((folder / name).read_bytes())
    return digest.hexdigest()[:16]


#: What the dialogue phase plays (in its resume digest: a phase saved by another version is played again).
DIALOGUE_PHASE = "robot-engine-2"


def dialogue_phase(plan: Plan, out: Path, policies: Path) -> dict:
    """The learned policy alone, the rules alone, and the shipped combination, on the same objects.

    Each dialogue is the robot's own (:func:`dialogue.policy_study.play`, as ``simulate --report``
    plays them): R_glob pays the success reward only for the tutor's own label settled.
    """
    from dialogue.corpus import load_corpus
    from dialogue.policies.control import load_dialogue_policy
    from dialogue.policy_study import draw_objects, play
    from dialogue.simulator import TutorSimulator

    path = out / "dialogue_policies.json"
    digest = plan.digest("dialogues", str(plan.dialogues), DIALOGUE_PHASE, _policies_digest(policies))
    if path.exists():
        saved = read_versioned_json(path, FORMAT + "/dialogues", {VERSION})
        if saved.get("digest") == digest:
            return saved["policies"]
    config = plan.config
    corpus = load_corpus(config.paths.resolve("corpora"))
    tutor = TutorSimulator.from_config(config, corpus, with_text=False)
    combined, rules, _ = _policies(config, policies)
    learned = load_dialogue_policy(policies / "dialogue.json")  # alone: no rules; a backed-off table's own rows
    values = sorted(corpus.values(config.dialogue.attributes[0]))
    objects = draw_objects(values, plan.dialogues, np.random.default_rng([config.seed, 1]))
    results = {}
    for name, policy in (("learned", learned), ("rules", rules), ("shipped", combined)):
        records = play(name, policy, tutor, objects, config, threshold=1.0, seed=config.seed)
        results[name] = {"r_glob": [r.reward for r in records], "cost": [r.cost for r in records],
                         "penalty": [r.penalty for r in records]}
    write_versioned_json(path, FORMAT + "/dialogues", VERSION, {"digest": digest, "policies": results})
    return results


# ----------------------------------------------------------------------------- statistics and outputs


def summarise(folds: Sequence[dict], dialogues: dict) -> dict:
    """Per setting the per-bin curves (mean, CI), per fold totals, and the tests between settings.

    The ANOVA and post-hoc tests are over FT, RT and RLT (the paper's); every extra RLT
    variant is tested the same way in place of RLT, with its own claim.
    """
    names = list(folds[0]["settings"])
    settings: dict[str, dict] = {}
    fold_acc: dict[str, list[float]] = {}
    fold_cost: dict[str, list[float]] = {}
    for name in names:
        acc_curves = [[b["acc_loc"] for b in f["settings"][name]] for f in folds]
        cost_curves = [[b["cumulative_cost"] for b in f["settings"][name]] for f in folds]
        thresholds = [[b["threshold"] for b in f["settings"][name]] for f in folds]
        acc_mean, acc_ci = mean_ci_per_bin(acc_curves)
        cost_mean, cost_ci = mean_ci_per_bin(cost_curves)
        thr_mean, _ = mean_ci_per_bin(thresholds)
        fold_acc[name] = [float(np.mean(c)) for c in acc_curves]
        fold_cost[name] = [c[-1] for c in cost_curves]
        settings[name] = {
            "local_accuracy": {"mean": acc_mean, "ci95": acc_ci},
            "cumulative_cost": {"mean": cost_mean, "ci95": cost_ci},
            "threshold": {"mean": thr_mean},
            "per_fold": {"mean_acc_loc": fold_acc[name], "total_cost": fold_cost[name]},
            "mean_acc_loc": dict(zip(("mean", "ci95"), mean_ci(fold_acc[name]), strict=True)),
            "total_cost": dict(zip(("mean", "ci95"), mean_ci(fold_cost[name]), strict=True)),
        }
    paired = len(folds) >= 2

    def tests(rlt: str) -> dict:
        chosen = ("FT", "RT", rlt)
        groups = [{k: v[k] for k in chosen} for v in (fold_acc, fold_cost)]
        if rlt != "RLT":  # name the variant RLT in the pairs, so one claim test reads both
            groups = [{("RLT" if k == rlt else k): v for k, v in g.items()} for g in groups]
        return {"local_accuracy": compare(groups[0]) if paired else None,
                "cumulative_cost": compare(groups[1]) if paired else None}

    stats = tests("RLT")
    variants = {name: tests(name) for name in names if name not in SETTINGS}
    policy_stats = {}
    for metric in ("r_glob", "cost", "penalty"):
        groups = {name: values[metric] for name, values in dialogues.items()}
        policy_stats[metric] = {"means": {n: dict(zip(("mean", "ci95"), mean_ci(v), strict=True))
                                          for n, v in groups.items()},
                                "tests": compare(groups) if all(np.ptp(v) > 0 for v in groups.values()) else None}
    return {"settings": settings, "stats": stats, "dialogue_policies": policy_stats, "claim": _claim(stats),
            "variants": {name: {"stats": v, "claim": _claim(v)} for name, v in variants.items()}}


def _claim(stats: dict) -> dict | None:
    """The paper's claim, tested: RLT's cost below FT's and RT's, its Acc_loc not significantly below FT's."""
    if stats["cumulative_cost"] is None:
        return None
    cost = stats["cumulative_cost"]["pairs"]
    acc = stats["local_accuracy"]["pairs"]

    def below(pair: dict, sign: float) -> bool:
        return pair["p_holm"] is not None and pair["p_holm"] < 0.05 and sign * pair["mean_difference"] < 0

    vs_ft, vs_rt = cost["FT vs RLT"], cost["RT vs RLT"]
    acc_ft = acc["FT vs RLT"]
    return {
        "cost_below_FT": below(vs_ft, -1.0),
        "cost_below_RT": below(vs_rt, -1.0),
        "acc_not_significantly_below_FT": not below(acc_ft, -1.0),
        "met": below(vs_ft, -1.0) and below(vs_rt, -1.0) and not below(acc_ft, -1.0),
    }


def cpu_model() -> str:
    """The CPU model as lscpu names it (every speed figure is printed beside it)."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return platform.processor() or "unknown CPU"


def write_outputs(out: Path, results: dict) -> None:
    """results.json, acc_loc.csv, cumulative_cost.csv, figure5.png, report.md."""
    write_versioned_json(out / "results.json", FORMAT, VERSION, results)
    settings = results["settings"]
    names = list(settings)
    for metric, name in (("local_accuracy", "acc_loc"), ("cumulative_cost", "cumulative_cost")):
        header = ["bin", *(f"{s}_{k}" for s in names for k in ("mean", "ci95"))]
        rows = [",".join(header)]
        for i in range(len(settings[names[0]][metric]["mean"])):
            cells = [str(i)] + [f"{settings[s][metric][k][i]:.6g}" for s in names for k in ("mean", "ci95")]
            rows.append(",".join(cells))
        atomic_write_text(out / f"{name}.csv", "\n".join(rows) + "\n")
    _figure(out / "figure5.png", settings, results["plan"])
    atomic_write_text(out / "report.md", _report(results))


COLOURS = {"FT": "#1f77b4", "RT": "#ff7f0e", "RLT": "#2ca02c"}
EXTRA_COLOURS = ("#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")


def _figure(path: Path, settings: dict, plan: dict) -> None:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from robotio.atomic import atomic_write_bytes

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, metric, title, ylabel in ((axes[0], "local_accuracy", "(a) local accuracy per bin", "Acc_loc"),
                                      (axes[1], "cumulative_cost", "(b) cumulative tutoring cost", "cost")):
        for i, name in enumerate(settings):
            mean = np.asarray(settings[name][metric]["mean"])
            ci = np.asarray(settings[name][metric]["ci95"])
            x = np.arange(1, len(mean) + 1)
            colour = COLOURS.get(name, EXTRA_COLOURS[i % len(EXTRA_COLOURS)])
            style = "-" if name in SETTINGS else "--"
            ax.plot(x, mean, style, label=name, color=colour, linewidth=1.8)
            ax.fill_between(x, mean - ci, mean + ci, color=colour, alpha=0.18 if name in SETTINGS else 0.08,
                            linewidth=0)
        ax.set_title(title)
        ax.set_xlabel("learning step (bin)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_ylim(0, 1.02)
    folds = plan["protocol"]["folds"]
    fig.suptitle(f"FT, RT and RLT over {folds} folds (mean, 95% CI)" + (" - quick preset" if plan["quick"] else ""))
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())


def _p(value: float | None) -> str:
    return "n/a" if value is None else (f"{value:.2g}" if value < 0.001 else f"{value:.3f}")


def _report(results: dict) -> str:
    plan, settings, stats = results["plan"], results["settings"], results["stats"]
    p = plan["protocol"]
    lines = [
        "# Experiment report", "",
        f"Run on {results['machine']['cpu']} ({results['machine']['cores']} cores), "
        f"{results['timing']['total_seconds']:.0f} s in all"
        + (" (quick preset)" if plan["quick"] else "") + ".", "",
        "## What was run", "",
        f"- World: {plan['dataset'] or 'the embedded synthetic world'}; {plan['dataset_sampling']['images_per_object']}"
        f" views per object ({plan['dataset_sampling']['learn_fraction']:.0%} learned, "
        f"{plan['dataset_sampling']['test_fraction']:.0%} classified).",
        (f"- Training: none here; the tables in {plan['policies']} were evaluated (their own training is recorded in "
         "their `trained` field)." if plan["policies"] else
         f"- Training: {p['episodes']} episodes on {p['train_instances']} instances of {p['train_classes']} classes, "
         f"bins of {p['train_bin_size']}."),
        f"- Test: {p['folds']} folds, each {p['test_instances']} instances of {p['test_classes']} classes met "
        f"{p['repeats']} times in a reshuffled order, bins of {p['test_bin_size']}; FT, RT and RLT on the same "
        "instances and order in a fold.",
        f"- Seed {plan['seed']}; every setting is in `results.json`.", "",
        "## Totals (mean over folds, 95% CI)", "",
        "| setting | cumulative cost | mean Acc_loc | final threshold |", "|---|---|---|---|",
    ]
    for name in settings:
        s = settings[name]
        lines.append(f"| {name} | {s['total_cost']['mean']:.1f} ± {s['total_cost']['ci95']:.1f} | "
                     f"{s['mean_acc_loc']['mean']:.3f} ± {s['mean_acc_loc']['ci95']:.3f} | "
                     f"{s['threshold']['mean'][-1]:.2f} |")
    lines += ["", "## Tests", ""]
    for metric, label in (("cumulative_cost", "cumulative cost"), ("local_accuracy", "mean Acc_loc")):
        result = stats.get(metric)
        if result is None:
            lines.append(f"- {label}: one fold only, no test.")
            continue
        a = result["anova"]
        lines.append(f"- {label}: one-way ANOVA F = {a['F'] if a['F'] is None else round(a['F'], 2)}, "
                     f"p = {_p(a['p'])}, eta² = {a['eta_squared'] if a['eta_squared'] is None else round(a['eta_squared'], 3)}")
        for pair, t in result["pairs"].items():
            d = "n/a" if t["cohens_d"] is None else f"{t['cohens_d']:.2f}"
            lines.append(f"  - {pair}: difference {t['mean_difference']:+.3f}, paired t p = {_p(t['p'])}, "
                         f"Holm p = {_p(t['p_holm'])}, Cohen's d_z = {d}")
    claim = results.get("claim")
    lines += ["", "## The paper's claim", ""]
    if claim is None:
        lines.append("Not tested (fewer than two folds).")
    else:
        lines.append(f"The paper: RLT's cumulative cost is significantly below FT's (p < {PAPER['anova_cost_p_vs_FT']:g}) "
                     f"and RT's (p < {PAPER['anova_cost_p_vs_RT']:g}) at no significant loss of accuracy.")
        lines.append("")
        lines.append(f"- RLT cost below FT (Holm p < 0.05): {'yes' if claim['cost_below_FT'] else 'no'}")
        lines.append(f"- RLT cost below RT (Holm p < 0.05): {'yes' if claim['cost_below_RT'] else 'no'}")
        lines.append(f"- RLT Acc_loc not significantly below FT: {'yes' if claim['acc_not_significantly_below_FT'] else 'no'}")
        lines.append("")
        missing = [what for what, ok in (("RLT's cost is not significantly below FT's", claim["cost_below_FT"]),
                                         ("RLT's cost is not significantly below RT's", claim["cost_below_RT"]),
                                         ("RLT's Acc_loc is significantly below FT's",
                                          claim["acc_not_significantly_below_FT"])) if not ok]
        lines.append("This run agrees with the paper." if claim["met"] else
                     "This run does not reproduce the whole claim: " + "; ".join(missing) + ".")
    if results.get("variants"):
        lines += ["", "## The RLT with reliability signals in its state", "",
                  "Each variant is trained and played like RLT, on the same folds; its tests replace RLT by it.", "",
                  "| setting | cost vs FT (Holm p) | cost vs RT (Holm p) | Acc_loc vs FT (Holm p) | claim met |",
                  "|---|---|---|---|---|"]
        for name, variant in results["variants"].items():
            if variant["stats"]["cumulative_cost"] is None:
                continue
            cost, acc = variant["stats"]["cumulative_cost"]["pairs"], variant["stats"]["local_accuracy"]["pairs"]
            cells = [f"{-cost['FT vs RLT']['mean_difference']:+.1f} ({_p(cost['FT vs RLT']['p_holm'])})",
                     f"{-cost['RT vs RLT']['mean_difference']:+.1f} ({_p(cost['RT vs RLT']['p_holm'])})",
                     f"{-acc['FT vs RLT']['mean_difference']:+.3f} ({_p(acc['FT vs RLT']['p_holm'])})",
                     "yes" if variant["claim"]["met"] else "no"]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "## Dialogue policies (simulated tutor, same dialogues)", "",
              "| policy | R_glob | cost | penalty |", "|---|---|---|---|"]
    dp = results["dialogue_policies"]
    for name in dp["r_glob"]["means"]:
        cells = [f"{dp[m]['means'][name]['mean']:.2f} ± {dp[m]['means'][name]['ci95']:.2f}"
                 for m in ("r_glob", "cost", "penalty")]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    tests = dp["r_glob"]["tests"]
    if tests is not None:
        lines.append("")
        lines.append(f"R_glob: ANOVA p = {_p(tests['anova']['p'])}; " + "; ".join(
            f"{pair} {t['mean_difference']:+.2f} (Holm p = {_p(t['p_holm'])}, d_z = "
            f"{'n/a' if t['cohens_d'] is None else round(t['cohens_d'], 2)})" for pair, t in tests["pairs"].items()))
    lines += ["", "![Figure 5](figure5.png)", ""]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- the whole run


def run_experiment(plan: Plan, out: str | Path, jobs: int = 1, backend: str = "local",
                   show_progress: bool | None = None, log: Callable[[str], None] = lambda _: None) -> dict:
    """Run (or finish) the plan into ``out``; returns the results written to ``results.json``."""
    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend {backend!r}: local or ray")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    timing: dict[str, float] = {}

    def phase(name: str, t0: float) -> None:
        timing[name] = round(time.perf_counter() - t0, 2)
        log(f"{name}: {timing[name]:.1f} s")

    t0 = time.perf_counter()
    world, train, tests = open_world(plan, show_progress)
    needed = sorted({i for t in tests for i in t} | (set() if plan.policies and not plan.variants else set(train)))
    world.compute_features(needed, show_progress=show_progress)  # training instances only when training
    known: dict[str, WorldObject] = {}
    train_objects = [] if plan.policies else world_objects(world, train, known)
    fold_objects = [world_objects(world, t, known) for t in tests]
    phase("features_seconds", t0)

    t0 = time.perf_counter()
    if plan.variants and not train_objects:
        train_objects = world_objects(world, train, known)  # the variants are trained here even with given tables
    trainings = ([] if plan.policies else [()]) + list(plan.variants)
    folders = training_phase(plan, out, train_objects, trainings, jobs if backend == "local" else 1, show_progress)
    policies = Path(plan.policies) if plan.policies else folders[()]
    variants = [(variant_name(v), plan.variant_config(v), folders[v]) for v in plan.variants]
    phase("training_seconds", t0)

    t0 = time.perf_counter()
    folds = folds_phase(plan, out, fold_objects, policies, jobs, backend, show_progress, variants)
    phase("folds_seconds", t0)

    t0 = time.perf_counter()
    dialogues = dialogue_phase(plan, out, policies)
    phase("dialogue_policies_seconds", t0)

    results = summarise(folds, dialogues)
    timing["total_seconds"] = round(time.perf_counter() - started, 2)
    results.update({
        "plan": plan.as_dict(), "policies_folder": str(policies), "timing": timing,
        "machine": {"cpu": cpu_model(), "cores": os.cpu_count()},
        "folds": [{"fold": f["fold"], "seed": f["seed"], "instances": f["instances"]} for f in folds],
        "training_instances": train,
    })
    write_outputs(out, results)
    return results
