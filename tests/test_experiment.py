"""The experiment: statistics that can be checked by hand, folds that resume, and one real run."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats
from stub_perception import gaussian_world

from dialogue import experiment
from dialogue.config import Config, ProtocolConfig
from dialogue.experiment import Plan, folds_phase, summarise, write_outputs
from dialogue.significance import compare, mean_ci, mean_ci_per_bin

SHIPPED = Config().paths.resolve("policies")


# ----------------------------------------------------------------------------- statistics


def test_mean_ci_is_students_t_interval():
    values = [3.0, 5.0, 4.0, 6.0, 2.0]
    mean, half = mean_ci(values)
    low, high = stats.t.interval(0.95, 4, loc=4.0, scale=stats.sem(values))
    assert mean == 4.0 and half == pytest.approx((high - low) / 2)
    assert mean_ci([7.0]) == (7.0, 0.0)
    means, halves = mean_ci_per_bin([[1, 2], [3, 4]])
    assert means == [2.0, 3.0] and halves[0] == pytest.approx(halves[1]) and halves[0] > 0
    with pytest.raises(ValueError, match="same bins"):
        mean_ci_per_bin([[1, 2], [3]])


def test_compare_finds_a_real_difference_and_not_a_made_up_one():
    rng = np.random.default_rng(0)
    base = rng.normal(100, 5, 10)
    ft, rt, rlt = (base + shift + rng.normal(0, 1, 10) for shift in (30, 10, 0))
    result = compare({"FT": ft, "RT": rt, "RLT": rlt})
    assert result["anova"]["p"] < 1e-6 and 0 < result["anova"]["eta_squared"] <= 1
    pair = result["pairs"]["FT vs RLT"]
    assert pair["mean_difference"] == pytest.approx(30, abs=1.5) and pair["p_holm"] < 1e-6 and pair["cohens_d"] > 5
    for p in result["pairs"].values():  # Holm never lowers a p-value
        assert p["p_holm"] >= p["p"]
    assert result["pairs"]["FT vs RT"]["p"] == pytest.approx(stats.ttest_rel(ft, rt).pvalue)  # paired
    same = compare({"A": rlt, "B": rlt[::-1]})  # the same values, paired otherwise: no difference at all
    assert same["pairs"]["A vs B"]["mean_difference"] == pytest.approx(0) and same["pairs"]["A vs B"]["p_holm"] > 0.9


# ----------------------------------------------------------------------------- folds on a stub world


@pytest.fixture(scope="module")
def small_plan():
    config = Config(protocol=ProtocolConfig(test_bin_size=4, folds=3, repeats=2))
    world = gaussian_world(classes=4, instances=24, seed=2, spread=0.4)
    fold_objects = [world[0:8], world[8:16], world[16:24]]
    return Plan(config, dialogues=60), fold_objects


def test_folds_resume_and_the_parallel_run_is_the_serial_run(tmp_path, small_plan, monkeypatch):
    plan, fold_objects = small_plan
    serial = folds_phase(plan, tmp_path / "serial", fold_objects, SHIPPED, jobs=1, backend="local",
                         show_progress=False)
    parallel = folds_phase(plan, tmp_path / "parallel", fold_objects, SHIPPED, jobs=2, backend="local",
                           show_progress=False)
    assert [f["settings"] for f in serial] == [f["settings"] for f in parallel]
    for fold in serial:  # every setting met the same instances in the same order
        assert {len(bins) for bins in fold["settings"].values()} == {4}
    assert serial[0]["settings"] != serial[1]["settings"]

    (tmp_path / "serial" / "folds" / "fold-01.json").unlink()  # a run killed before fold 1 was written
    played = []
    real = experiment.play_fold
    monkeypatch.setattr(experiment, "play_fold", lambda *a: played.append(a[3]) or real(*a))
    again = folds_phase(plan, tmp_path / "serial", fold_objects, SHIPPED, jobs=1, backend="local",
                        show_progress=False)
    assert played == [1] and again == serial  # only the missing fold was played, and the same way


def test_outputs_hold_the_curves_the_tests_and_figure5(tmp_path, small_plan):
    plan, fold_objects = small_plan
    folds = folds_phase(plan, tmp_path, fold_objects, SHIPPED, jobs=1, backend="local", show_progress=False)
    dialogues = experiment.dialogue_phase(plan, tmp_path, SHIPPED)
    results = summarise(folds, dialogues)
    results.update({"plan": plan.as_dict(), "timing": {"total_seconds": 1.0},
                    "machine": {"cpu": "test", "cores": 2}})
    write_outputs(tmp_path, results)
    saved = json.loads((tmp_path / "results.json").read_text())
    for name in ("FT", "RT", "RLT"):
        setting = saved["settings"][name]
        assert len(setting["local_accuracy"]["mean"]) == len(setting["local_accuracy"]["ci95"]) == 4
        cost = setting["cumulative_cost"]["mean"]
        assert cost == sorted(cost)  # cumulative
        per_fold = [f["settings"][name][-1]["cumulative_cost"] for f in folds]
        assert setting["per_fold"]["total_cost"] == per_fold
        assert setting["total_cost"]["mean"] == pytest.approx(np.mean(per_fold))
    ft = saved["settings"]["FT"]
    assert all(t == 1.0 for t in ft["threshold"]["mean"])  # FT never trusts
    for metric in ("local_accuracy", "cumulative_cost"):
        assert set(saved["stats"][metric]["pairs"]) == {"FT vs RT", "FT vs RLT", "RT vs RLT"}
    assert set(saved["dialogue_policies"]["r_glob"]["means"]) == {"learned", "rules", "shipped"}
    success = plan.config.dialogue.success_reward
    for name, played in dialogues.items():  # the robot's reward: the 10 only for the tutor's label settled
        paid = [r + c + p for r, c, p in zip(played["r_glob"], played["cost"], played["penalty"], strict=True)]
        assert all(x == pytest.approx(0) or x == pytest.approx(success) for x in paid), name
        assert any(x == pytest.approx(success) for x in paid), name
    assert (tmp_path / "acc_loc.csv").read_text().splitlines()[0].startswith("bin,FT_mean,FT_ci95")
    assert len((tmp_path / "cumulative_cost.csv").read_text().splitlines()) == 5
    png = (tmp_path / "figure5.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    report = (tmp_path / "report.md").read_text()
    assert "## The paper's claim" in report and "ANOVA" in report and "figure5.png" in report


def test_an_rlt_with_reliability_signals_is_played_and_tested_beside_the_printed_one(tmp_path, small_plan):
    import shutil

    from dialogue.policies.sarsa import QTable, save_q_table
    from dialogue.policies.threshold import THRESHOLD_ACTIONS, THRESHOLD_MDP, threshold_state_keys

    plan, fold_objects = small_plan
    plan = Plan(plan.config, dialogues=40, variants=(("known",),))
    variant_config = plan.variant_config(("known",))
    folder = tmp_path / "policies-known"
    folder.mkdir()
    shutil.copy(SHIPPED / "dialogue.json", folder / "dialogue.json")
    table = QTable(THRESHOLD_ACTIONS)  # lowers once it knows three or more classes, keeps before
    for key in threshold_state_keys(variant_config.threshold):
        table.add(key, THRESHOLD_ACTIONS.index("lower" if key.endswith(("k2", "k3", "k4")) else "keep"), 1.0)
    save_q_table(folder / "threshold.json", table, THRESHOLD_MDP, variant_config.threshold.state, {})
    folds = folds_phase(plan, tmp_path, fold_objects, SHIPPED, jobs=1, backend="local", show_progress=False,
                        variants=[("RLT+known", variant_config, folder)])
    assert all(list(f["settings"]) == ["FT", "RT", "RLT", "RLT+known"] for f in folds)
    thresholds = [b["threshold"] for b in folds[0]["settings"]["RLT+known"]]
    assert thresholds[0] == 1.0 and min(thresholds) < 1.0  # it kept while it knew little, then lowered
    results = summarise(folds, experiment.dialogue_phase(plan, tmp_path, SHIPPED))
    variant = results["variants"]["RLT+known"]
    assert set(variant["stats"]["cumulative_cost"]["pairs"]) == {"FT vs RT", "FT vs RLT", "RT vs RLT"}
    assert variant["claim"] is not None and results["claim"] is not None
    results.update({"plan": plan.as_dict(), "timing": {"total_seconds": 1.0}, "machine": {"cpu": "test", "cores": 2}})
    write_outputs(tmp_path, results)
    assert "RLT+known" in (tmp_path / "report.md").read_text()
    assert "RLT+known_mean" in (tmp_path / "acc_loc.csv").read_text().splitlines()[0]


@pytest.mark.slow  # two spawned workers import torch and compile the kernels: ~30 s here
def test_trainings_in_worker_processes_are_the_trainings_in_this_one(tmp_path, small_plan):
    plan, fold_objects = small_plan
    config = plan.config.model_copy(update={"protocol": plan.config.protocol.model_copy(update={"episodes": 2})})
    plan = Plan(config, variants=(("known",),))
    trainings = [(), ("known",)]
    serial = experiment.training_phase(plan, tmp_path / "serial", fold_objects[0], trainings, 1, False)
    parallel = experiment.training_phase(plan, tmp_path / "parallel", fold_objects[0], trainings, 2, False)
    assert serial[("known",)].name == parallel[("known",)].name == "policies-known"
    for variant in trainings:
        tables = [json.loads((run[variant] / "threshold.json").read_text()) for run in (serial, parallel)]
        assert tables[0]["q"] == tables[1]["q"] and tables[0]["visits"] == tables[1]["visits"]
    known = json.loads((parallel[("known",)] / "threshold.json").read_text())
    assert known["state_features"] == ["curThreshold", "levelRel", "known"]


@pytest.mark.slow  # a Ray worker's first fold takes ~35 s here (a fresh process: imports, kernels); local: 3 s
def test_ray_backend_runs_the_folds_as_tasks(tmp_path, small_plan):
    ray = pytest.importorskip("ray")
    plan, fold_objects = small_plan
    local = folds_phase(plan, tmp_path / "local", fold_objects[:1], SHIPPED, jobs=1, backend="local",
                        show_progress=False)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        remote = folds_phase(plan, tmp_path / "ray", fold_objects[:1], SHIPPED, jobs=1, backend="ray",
                             show_progress=False)
    finally:
        ray.shutdown()
    assert [f["settings"] for f in remote] == [f["settings"] for f in local]


# ----------------------------------------------------------------------------- the real thing, small


def test_evaluate_on_a_washington_folder_with_the_real_eyes(tmp_path):
    """The whole verb: a rendered Washington-layout world, CNN features, training, folds, report."""
    from dialogue.__main__ import main
    from vision.datasets import WorldSpec, generate_world

    categories = ("apple", "banana", "bowl", "coffee_mug", "lemon", "lime", "soda_can", "stapler")
    root = generate_world(tmp_path / "world", WorldSpec(seed=1, categories=categories, instances=2, frames=4),
                          workers=1)
    (tmp_path / "config.yaml").write_text(
        "protocol: {train_classes: 2, train_instances: 4, train_bin_size: 2, episodes: 4,\n"
        "           test_classes: 4, test_instances: 8, test_bin_size: 4, folds: 2}\n"
        "dataset: {images_per_object: 8}\n"
        "features: {precision: float32}\n"
        f"paths: {{cache: {tmp_path / 'cache'}}}\n")
    out = tmp_path / "out"
    args = ["--config", str(tmp_path / "config.yaml"), "evaluate", "--dataset", str(root), "--out", str(out),
            "--dialogues", "50", "--jobs", "1", "--no-progress"]
    assert main(args) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["plan"]["dataset"] == str(root) and results["plan"]["protocol"]["episodes"] == 4
    assert len(results["folds"]) == 2 and results["folds"][0]["instances"] != results["folds"][1]["instances"]
    assert all(not set(f["instances"]) & set(results["training_instances"]) for f in results["folds"])
    for name in ("FT", "RT", "RLT"):
        assert len(results["settings"][name]["local_accuracy"]["mean"]) == 4  # 8 instances x 2, bins of 4
    trained = json.loads((out / "policies" / "threshold.json").read_text())["trained"]
    assert trained["episodes"] == 4
    stamp = (out / "results.json").stat().st_mtime_ns
    assert main(args) == 0  # finished phases are kept: nothing is trained or played again
    assert json.loads((out / "policies" / "threshold.json").read_text())["trained"] == trained
    assert (out / "results.json").stat().st_mtime_ns > stamp
