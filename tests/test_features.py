"""CNN features on torch: the shipped ImageNet backbone, determinism, precision, channel averaging, pluggable
networks (the exported runtimes and the choice between them: tests/test_runtimes.py)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch

from vision.config import FeatureConfig
from vision.datasets import RGBDDataset, WorldSpec, generate_world
from vision.features import (
    FeatureExtractor,
    backbone_identity,
    bfloat16_native,
    pipeline_key,
    resolve_precision,
)
from vision.preprocess import RGBDView, prepare_view

needs_bf16 = pytest.mark.skipif(not bfloat16_native(), reason="this CPU has no native bfloat16 (oneDNN)")


def on_torch(**settings) -> FeatureConfig:
    return FeatureConfig(runtime="torch", **{"precision": "float32", **settings})


@pytest.fixture(scope="module")
def extractor():
    return FeatureExtractor(on_torch(batch_size=4, threads=2))


def object_views(n=3, seed=0):
    rng = np.random.default_rng(seed)
    views = []
    for _ in range(n):
        # a smooth random scene (pure pixel noise shows nothing: vision.preprocess.shows_nothing)
        coarse = rng.integers(0, 255, (6, 5, 3)).astype(np.float32)
        rgb = np.clip(cv2.resize(coarse, (50, 60), interpolation=cv2.INTER_CUBIC) + rng.normal(0, 4, (60, 50, 3)),
                      0, 255).astype(np.uint8)
        yy, xx = np.mgrid[:60, :50]
        depth = (800 + 0.5 * (xx - 25) ** 2 / 10 + rng.normal(0, 1, (60, 50))).astype(np.uint16)
        views.append(RGBDView(rgb, depth, None))
    return views


def test_pooled_1280_features_per_view(extractor):
    features = extractor.features(object_views(5))
    assert features.shape == (5, 1280) and features.dtype == np.float32
    assert np.isfinite(features).all() and (features >= 0).all()  # pooled after ReLU6


def cosines(a, b):
    return np.sum(a * b, axis=1) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))


def test_features_are_deterministic(extractor):
    views = object_views(3)
    first, second = extractor.features(views), extractor.features(views)
    assert np.array_equal(first, second)
    fp32 = FeatureExtractor(on_torch(batch_size=4, threads=2))
    other = FeatureExtractor(on_torch(batch_size=2, threads=1, channels_last=False))
    assert np.allclose(fp32.features(views), other.features(views), atol=1e-4)  # layout/threads change rounding only
    assert other.key == fp32.key


def test_batches_side_by_side_give_the_features_of_batches_in_turn(extractor):
    """Worker threads (one torch thread each) change nothing but the speed."""
    import threading

    import torch

    images = np.random.default_rng(0).integers(0, 256, (10, 224, 224, 3), dtype=np.uint8)
    threads = torch.get_num_threads()
    side_by_side = extractor.embed(images)  # 3 batches of 4, 4, 2 on 2 workers
    in_turn = np.concatenate([extractor.embed(images[s:s + 4]) for s in range(0, 10, 4)])  # one batch per call
    assert np.array_equal(side_by_side, in_turn)
    assert torch.get_num_threads() == threads  # the caller's own setting is untouched
    seen = []
    later = threading.Thread(target=lambda: seen.append(torch.get_num_threads()))
    later.start()
    later.join()
    assert seen == [threads]  # and so is the default of threads started later


@needs_bf16
def test_bfloat16_features_are_deterministic():
    views = object_views(3)
    bf16 = FeatureExtractor(on_torch(batch_size=4, threads=2, precision="bfloat16"))
    first = bf16.features(views)
    assert np.array_equal(first, bf16.features(views))
    other = FeatureExtractor(on_torch(batch_size=2, threads=1, channels_last=False, precision="bfloat16"))
    assert cosines(first, other.features(views)).min() > 0.9999  # layout/threads change rounding only
    assert other.key == bf16.key


def test_precision_is_named_in_the_cache_key(extractor):
    assert resolve_precision("float32") == "float32" and resolve_precision("bfloat16") == "bfloat16"
    with pytest.raises(ValueError, match="precision must be"):
        resolve_precision("half")
    fp32, bf16 = (pipeline_key(FeatureConfig(precision=p), "net-0") for p in ("float32", "bfloat16"))
    assert fp32 != bf16 and "bf16" in bf16
    # pinned: a new key is a decision (pipeline 2: views that show nothing have zero features)
    assert fp32 == "net-0-224px-30632054234d"
    assert extractor.precision == "float32" and extractor.runtime == "torch"
    assert extractor.key == pipeline_key(FeatureConfig(precision="float32"), extractor.backbone_id)
    assert FeatureExtractor(on_torch(precision="bfloat16")).key != extractor.key


def test_the_streamlined_network_computes_the_packages_features():
    from vision.features import load_backbone

    net = load_backbone("efficientnet-lite0")[0].eval()
    x = (torch.from_numpy(np.stack(object_views(2)[0].rgb[None].repeat(2, 0))).float() - 127) / 128
    x = torch.nn.functional.interpolate(x.permute(0, 3, 1, 2), size=224)
    with torch.inference_mode():
        expected = torch.nn.functional.adaptive_avg_pool2d(net.net.extract_features(x), 1).flatten(1)
        assert torch.equal(net(x), expected)  # the same arithmetic as the package
        streamlined = net.streamlined("float32")(x)
    assert torch.allclose(streamlined, expected, atol=1e-4)  # folded batch norms: rounding only
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in net.streamlined("float32").modules())


@pytest.fixture(scope="module")
def rendered_views(tmp_path_factory):
    spec = WorldSpec(seed=1, categories=("apple", "coffee_mug", "cereal_box"), instances=1, frames=2)
    dataset = RGBDDataset(generate_world(tmp_path_factory.mktemp("world") / "bf16", spec, workers=1))
    return [files.read() for name in dataset.instances for files in dataset.views(name)]


@needs_bf16
def test_bfloat16_features_of_rendered_views_match_float32(rendered_views):
    fp32 = FeatureExtractor(on_torch())
    bf16 = FeatureExtractor(on_torch(precision="bfloat16"))
    images, _ = fp32.prepare(rendered_views)  # RGB and colourised normals of 18 views
    a, b = fp32.embed(images), bf16.embed(images)
    assert b.dtype == np.float32 and b.shape == a.shape
    assert cosines(a, b).min() >= 0.999
    assert cosines(fp32.features(rendered_views), bf16.features(rendered_views)).min() >= 0.999


def test_rgb_and_depth_features_are_averaged(extractor):
    view = object_views(1)[0]
    rgb, depth = prepare_view(view, 224, blur=extractor.config.normals_blur)
    both = extractor.embed(np.stack([rgb, depth]))
    assert np.allclose(extractor.features([view])[0], both.mean(0), atol=1e-5)
    rgb_only = RGBDView(view.rgb)
    assert np.allclose(extractor.features([rgb_only])[0], both[0], atol=1e-5)


def test_the_backbone_is_really_imagenet_trained(extractor):
    # A trained network maps different images to clearly different features; an untrained
    # (random) one maps everything to nearly the same point after pooling.
    smooth = np.zeros((1, 224, 224, 3), np.uint8)
    smooth[0, :, :, 0] = np.linspace(0, 255, 224)[None, :]
    stripes = np.zeros((1, 224, 224, 3), np.uint8)
    stripes[0, ::8] = 255
    a, b = extractor.embed(smooth)[0], extractor.embed(stripes)[0]
    cosine = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    assert cosine < 0.9


class TinyNet(torch.nn.Module):
    def __init__(self):
        super().__init__()
        torch.manual_seed(0)
        self.conv = torch.nn.Conv2d(3, 8, 3, stride=4)

    def forward(self, x):
        return torch.relu(self.conv(x))  # (B, 8, h, w): the extractor pools it


def test_any_torch_module_plugs_in():
    net = TinyNet()
    extractor = FeatureExtractor(FeatureConfig(image_size=64, precision="float32"), backbone=net)
    assert extractor.features(object_views(2)).shape == (2, 8)
    assert extractor.dim == 8
    assert extractor.runtime == "torch"  # "auto": a network given as a module runs on torch


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # torch 2.13 deprecates jit.script
def test_a_torchscript_file_plugs_in_by_path(tmp_path):
    net = TinyNet().eval()
    path = tmp_path / "tiny.pt"
    torch.jit.script(net).save(str(path))
    from_file = FeatureExtractor(on_torch(backbone=str(path), image_size=64))
    from_module = FeatureExtractor(on_torch(image_size=64), backbone=net)
    views = object_views(2)
    assert np.allclose(from_file.features(views), from_module.features(views), atol=1e-5)
    assert from_file.key.startswith("torchscript-") and from_file.key != from_module.key


def test_a_torch_export_program_plugs_in_by_path(tmp_path):
    net = TinyNet().eval()
    path = tmp_path / "tiny.pt2"
    batch = {"x": {0: torch.export.Dim("batch")}}
    torch.export.save(torch.export.export(net, (torch.zeros(2, 3, 64, 64),), dynamic_shapes=batch), str(path))
    from_file = FeatureExtractor(on_torch(backbone=str(path), image_size=64))
    views = object_views(2)
    expected = FeatureExtractor(on_torch(image_size=64), backbone=net).features(views)
    assert np.allclose(from_file.features(views), expected, atol=1e-5)


def test_bad_backbones_give_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="no such TorchScript file"):
        backbone_identity(tmp_path / "absent.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a model")
    with pytest.raises(ValueError, match="not a TorchScript file"):
        FeatureExtractor(on_torch(backbone=str(junk)))


def test_bad_image_batches_are_refused(extractor):
    with pytest.raises(ValueError, match="uint8"):
        extractor.embed(np.zeros((1, 224, 224, 3), np.float32))


def test_what_shows_nothing_is_named_in_the_cache_key():
    """The settings that zero a view's features change what is cached: they are in the key."""
    base = on_torch()
    keys = {pipeline_key(config, "b") for config in (base, on_torch(min_contrast=2.0), on_torch(min_structure=0.4))}
    assert len(keys) == 3
