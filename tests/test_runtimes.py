"""The CNN's runtimes (torch, ONNX Runtime, OpenVINO, on one exported graph) and the choice of
runtime and precision by measurement, on fake CPUs with fake timings and on this one."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest
import torch
from pydantic import ValidationError

from robotio.atomic import read_versioned_json
from vision.autotune import CHOICES_FORMAT, CpuInfo, Plan, candidates, choose, installed_runtimes
from vision.config import FeatureConfig
from vision.datasets import RGBDDataset, WorldSpec, generate_world
from vision.features import FeatureExtractor, pipeline_key, resolve_precision
from vision.onnx_export import exported_backbone
from vision.runtimes import OnnxRuntimeBackbone, OpenVinoBackbone

#: A CPU with native bfloat16 (AMX), and one whose oneDNN accepts bfloat16 that it only emulates.
AMX_CPU = CpuInfo("Fake Xeon with AMX", "fake-amx", frozenset({"avx512f", "avx512_bf16", "amx_bf16"}))
AVX512_CPU = CpuInfo("Fake Xeon", "fake-avx512", frozenset({"avx512f", "avx512bw"}), onednn_bfloat16=True)
BOTH = {"onnxruntime": "1.0", "openvino": "1.0"}


def never(candidates):
    raise AssertionError(f"nothing should be measured, asked for {candidates}")


def timings(**seconds):
    """A fake measurement: seconds by 'runtime_precision', counting its calls."""
    def measure(cands):
        measure.calls.append(list(cands))
        return {c: seconds[f"{c[0]}_{c[1]}"] for c in cands}
    measure.calls = []
    return measure


# --- precision auto -----------------------------------------------------------------------------

def test_without_native_bfloat16_auto_is_float32_and_nothing_is_measured(tmp_path):
    torch_only = FeatureConfig(runtime="torch")
    assert choose(torch_only, "net-0", exportable=True, folder=tmp_path, cpu=AVX512_CPU, measure=never) == \
        Plan("torch", "float32")
    unknown_flags = CpuInfo("Some CPU", "some", None, onednn_bfloat16=False)
    assert choose(torch_only, "net-0", exportable=True, folder=tmp_path, cpu=unknown_flags, measure=never).precision \
        == "float32"
    assert not (tmp_path / "choices.json").exists()


@pytest.mark.parametrize(("bf16_seconds", "expected"), [(0.6, "bfloat16"), (0.95, "float32"), (1.7, "float32")])
def test_bfloat16_is_chosen_only_when_clearly_faster_than_float32(tmp_path, bf16_seconds, expected):
    measure = timings(torch_float32=1.0, torch_bfloat16=bf16_seconds)
    plan = choose(FeatureConfig(runtime="torch"), "net-0", exportable=True, folder=tmp_path, cpu=AMX_CPU,
                  measure=measure)
    assert plan.precision == expected and plan.runtime == "torch"
    assert measure.calls == [[("torch", "float32"), ("torch", "bfloat16")]]
    # unknown flags: oneDNN's claim admits bfloat16 as a candidate, and the measurement decides
    unknown = CpuInfo("Some CPU", "some", None, onednn_bfloat16=True)
    assert choose(FeatureConfig(runtime="torch"), "net-0", exportable=True, folder=tmp_path, cpu=unknown,
                  measure=measure).precision == expected


def test_auto_runtime_is_the_fastest_and_bfloat16_must_beat_every_float32_runtime(tmp_path):
    measure = timings(torch_float32=1.0, torch_bfloat16=0.8, onnxruntime_float32=0.6, openvino_float32=0.45)
    plan = choose(FeatureConfig(), "net-0", exportable=True, folder=tmp_path, cpu=AMX_CPU, measure=measure,
                  installed=BOTH)
    assert (plan.runtime, plan.precision) == ("openvino", "float32")  # bfloat16 beat torch's float32 only
    assert sorted(measure.calls[0]) == sorted([("torch", "float32"), ("onnxruntime", "float32"),
                                               ("openvino", "float32"), ("torch", "bfloat16")])
    assert plan.seconds["torch/bfloat16"] == 0.8
    faster = timings(torch_float32=1.0, torch_bfloat16=0.3, onnxruntime_float32=0.6, openvino_float32=0.45)
    plan = choose(FeatureConfig(), "net-1", exportable=True, folder=tmp_path, cpu=AMX_CPU, measure=faster,
                  installed=BOTH)
    assert (plan.runtime, plan.precision) == ("torch", "bfloat16")  # 0.3 s against 0.45 s: clearly faster
    only_onnx = timings(torch_float32=1.0, onnxruntime_float32=0.6)
    assert choose(FeatureConfig(), "net-2", exportable=True, folder=tmp_path, cpu=AVX512_CPU, measure=only_onnx,
                  installed={"onnxruntime": "1.0"}).runtime == "onnxruntime"


def test_user_networks_and_missing_packages_leave_torch(tmp_path):
    config = FeatureConfig(precision="float32")
    assert candidates(config, AVX512_CPU, exportable=False, installed=BOTH) == [("torch", "float32")]
    assert candidates(config, AVX512_CPU, exportable=True, installed={}) == [("torch", "float32")]
    with pytest.raises(ValueError, match="runs the exported default backbone only"):
        candidates(FeatureConfig(runtime="openvino"), AVX512_CPU, exportable=False, installed=BOTH)
    with pytest.raises(ValueError, match="not installed .pip install onnxruntime"):
        candidates(FeatureConfig(runtime="onnxruntime"), AVX512_CPU, exportable=True, installed={})
    with pytest.raises(ValidationError, match="bfloat16' runs on the torch runtime only"):
        FeatureConfig(precision="bfloat16", runtime="openvino")
    assert candidates(FeatureConfig(precision="bfloat16"), AVX512_CPU, True, BOTH) == [("torch", "bfloat16")]


def test_the_choice_is_stored_per_cpu_and_backbone_and_a_damaged_file_is_measured_again(tmp_path):
    config = FeatureConfig(runtime="torch")
    first = timings(torch_float32=1.0, torch_bfloat16=0.5)
    assert choose(config, "net-0", exportable=True, folder=tmp_path, cpu=AMX_CPU, measure=first).precision == "bfloat16"
    doc = read_versioned_json(tmp_path / "choices.json", CHOICES_FORMAT, {1})
    (key, entry), = doc["choices"].items()
    assert "fake-amx" in key and "net-0" in key and entry["precision"] == "bfloat16"
    # the same CPU and backbone: stored, not measured (and readable without building anything)
    assert choose(config, "net-0", exportable=True, folder=tmp_path, cpu=AMX_CPU, measure=None).precision == "bfloat16"
    # another CPU, another backbone: measured anew, beside the first
    other_cpu = CpuInfo("Fake Xeon with AMX", "fake-amx-2", AMX_CPU.flags)
    second = timings(torch_float32=1.0, torch_bfloat16=1.2)
    assert choose(config, "net-0", exportable=True, folder=tmp_path, cpu=other_cpu, measure=second).precision == "float32"
    assert choose(config, "net-9", exportable=True, folder=tmp_path, cpu=AMX_CPU, measure=None) is None
    assert len(second.calls) == 1 and len(read_versioned_json(tmp_path / "choices.json", CHOICES_FORMAT, {1})["choices"]) == 2
    (tmp_path / "choices.json").write_text('{"format": "robot-tutor.backbone-choices", "version": 1, "choi')
    again = timings(torch_float32=1.0, torch_bfloat16=0.5)
    assert choose(config, "net-0", exportable=True, folder=tmp_path, cpu=AMX_CPU, measure=again).precision == "bfloat16"
    assert len(again.calls) == 1 and json.loads((tmp_path / "choices.json").read_text())["version"] == 1


def test_the_cache_key_follows_the_resolved_precision(tmp_path):
    """Features cached when "auto" meant bfloat16 (oneDNN's claim) are not those of a CPU without it."""
    extractor = FeatureExtractor(FeatureConfig(runtime="torch"), cache=tmp_path, cpu=AVX512_CPU)
    assert extractor.precision == "float32" and extractor.timings is None
    float32_key = pipeline_key(FeatureConfig(precision="float32"), extractor.backbone_id)
    assert extractor.key == float32_key
    assert float32_key != pipeline_key(FeatureConfig(precision="bfloat16"), extractor.backbone_id)
    assert resolve_precision("auto", FeatureConfig(runtime="torch"), cache=tmp_path, cpu=AVX512_CPU) == "float32"


def test_a_runtime_that_cannot_be_built_here_is_left_out_of_the_choice(tmp_path, monkeypatch, caplog):
    import vision.onnx_export

    if not installed_runtimes():
        pytest.skip("neither onnxruntime nor openvino is installed")

    def broken(*args, **kwargs):
        raise RuntimeError("the exporter is broken")

    monkeypatch.setattr(vision.onnx_export, "exported_backbone", broken)
    config = FeatureConfig(image_size=32, batch_size=2)
    extractor = FeatureExtractor(config, cache=tmp_path, cpu=AVX512_CPU)
    assert extractor.runtime == "torch" and set(extractor.timings) == {"torch/float32"}
    assert "unavailable here (the exporter is broken)" in caplog.text
    # a stored choice that no longer builds (the package broken since) falls back to torch too
    monkeypatch.setattr("vision.autotune.choose", lambda *a, **k: Plan("openvino", "float32", {}))
    assert FeatureExtractor(config, cache=tmp_path, cpu=AVX512_CPU).runtime == "torch"
    with pytest.raises(RuntimeError, match="the exporter is broken"):  # asked for by name: no silent fallback
        FeatureExtractor(config.model_copy(update={"runtime": "openvino"}), cache=tmp_path, cpu=AVX512_CPU)


# --- the exported runtimes on real views ----------------------------------------------------------

@pytest.fixture(scope="module")
def world_views(tmp_path_factory):
    """Every view of two objects of the embedded world's renderer (12 views, RGB and depth)."""
    spec = WorldSpec(seed=2, categories=("coffee_mug", "banana"), instances=1, frames=2)
    dataset = RGBDDataset(generate_world(tmp_path_factory.mktemp("world") / "runtimes", spec, workers=1))
    return [files.read() for name in dataset.instances for files in dataset.views(name)]


@pytest.fixture(scope="module")
def runtime_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def torch_float32(world_views):
    """The reference: torch in float32, its extractor, the views' CNN inputs, their features and the views'."""
    extractor = FeatureExtractor(FeatureConfig(runtime="torch", precision="float32"))
    images, _ = extractor.prepare(world_views)
    return extractor, images, extractor.embed(images), extractor.features(world_views)


def cosines(a, b):
    return np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))


@pytest.mark.parametrize("runtime", ["onnxruntime", "openvino"])
def test_exported_runtimes_give_the_features_of_torch_float32(runtime, world_views, runtime_cache, torch_float32):
    reference, images, expected, expected_views = torch_float32
    # the machine's runtime folder, moved by the setting (not by a feature cache): the export lands there
    other = FeatureExtractor(FeatureConfig(runtime=runtime, runtime_cache=str(runtime_cache / "runtimes")))
    assert (other.runtime, other.precision, other.module) == (runtime, "float32", None)
    assert len(list((runtime_cache / "runtimes").glob("*.onnx"))) == 1
    got = other.embed(images)
    assert got.dtype == np.float32 and got.shape == expected.shape == (2 * len(world_views), 1280)
    assert cosines(expected, got).min() >= 0.999  # on every image of every view
    assert np.abs(expected - got).max() < 1e-4  # rounding only: why they share torch's cache key
    assert other.key == reference.key
    views = cosines(expected_views, other.features(world_views))
    assert len(views) == len(world_views) and views.min() >= 0.999
    one = other.features(world_views[:1])  # a view alone: its two images split over the workers
    assert np.array_equal(one, other.features(world_views[:1])) and cosines(one, expected_views[:1])[0] >= 0.999
    # an offline robot sends nothing: OpenVINO's usage telemetry is not started
    assert not [t.name for t in threading.enumerate() if t.name.startswith("openvino_telemetry")]


@pytest.mark.slow  # a real measurement of every runtime: a few seconds
def test_auto_measures_once_and_remembers(world_views, runtime_cache):
    first = FeatureExtractor(FeatureConfig(), cache=runtime_cache)
    assert set(first.timings) >= {"torch/float32", "onnxruntime/float32", "openvino/float32"}
    fastest_float32 = min(t for name, t in first.timings.items() if name.endswith("float32"))
    assert first.timings[f"{first.runtime}/{first.precision}"] <= fastest_float32  # never slower than float32
    second = FeatureExtractor(FeatureConfig(), cache=runtime_cache)
    assert (second.runtime, second.precision, second.timings) == (first.runtime, first.precision, first.timings)
    assert second.features(world_views[:2]).shape == (2, 1280)


# --- the export and its cache ---------------------------------------------------------------------

def tiny_net() -> torch.nn.Module:
    torch.manual_seed(0)
    return torch.nn.Sequential(torch.nn.Conv2d(3, 8, 3, stride=4), torch.nn.ReLU()).eval()  # (B, 8, h, w) maps


def test_the_export_is_cached_and_a_corrupt_or_stale_one_is_rebuilt(tmp_path):
    built = []

    def build():
        built.append(1)
        return tiny_net()

    config = FeatureConfig(image_size=32)
    data = exported_backbone(build, config, "tiny-0", tmp_path)
    (onnx_file,) = tmp_path.glob("tiny-0-32px-*.onnx")
    assert exported_backbone(build, config, "tiny-0", tmp_path) == data and len(built) == 1  # cached
    onnx_file.write_bytes(data[: len(data) // 2])  # truncated (a killed writer, a bad disk)
    assert exported_backbone(build, config, "tiny-0", tmp_path) == data and len(built) == 2
    assert onnx_file.read_bytes() == data
    onnx_file.with_suffix(".json").unlink()  # no index: not trusted
    assert exported_backbone(build, config, "tiny-0", tmp_path) == data and len(built) == 3
    # other settings (normalisation, weights) are another export, beside it
    exported_backbone(build, config.model_copy(update={"input_std": (64.0, 64.0, 64.0)}), "tiny-0", tmp_path)
    exported_backbone(build, config, "tiny-1", tmp_path)
    assert len(built) == 5 and len(list(tmp_path.glob("*.onnx"))) == 3
    # the graph takes the uint8 pixels and normalises them as the torch runtime does
    images = np.random.default_rng(0).integers(0, 256, (3, 32, 32, 3), dtype=np.uint8)
    x = (torch.from_numpy(images).permute(0, 3, 1, 2).float() - 127) / 128
    with torch.inference_mode():
        expected = tiny_net()(x).mean(dim=(2, 3)).numpy()
    for runtime in (OnnxRuntimeBackbone(data), OpenVinoBackbone(data, streams=1)):
        assert np.allclose(runtime(images), expected, atol=1e-5)
