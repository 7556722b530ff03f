"""The default backbone exported once to ONNX, cached beside the features.

What is exported is the float32 network the torch runtime runs (batch norms folded, see
``vision.features._PooledEfficientNet.streamlined``) with the input normalisation in front:
the graph takes the (B, S, S, 3) uint8 images the extractor prepares and returns (B, D)
float32 features, so ONNX Runtime and OpenVINO get the pixels as they are and fold the
normalisation into the first convolution. The batch dimension is dynamic.

On disk, under ``<cache>/runtimes/``: ``<backbone id>-<S>px-<digest>.onnx`` and, written
last, ``<same>.json`` (versioned: the export settings and the SHA-256 of the ``.onnx``).
The name carries the weights' hash and every export setting (input size, normalisation,
opset, the exporting torch's version, :data:`EXPORT_VERSION`), so a stale export is never
found; a file whose digest does not match (corrupt, truncated, or left by a killed
exporter) is exported again. Exporters take turns on the folder's lock.

The exporter is torch's TorchScript-based one (``dynamo=False``): it needs only the ``onnx``
package and took 1.6-2 s here, where the ``torch.export``-based one needs ``onnxscript``
and took 26 s for the same graph.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import warnings
from collections.abc import Callable
from pathlib import Path

from robotio.atomic import (
    FormatError,
    atomic_write_bytes,
    read_versioned_json,
    write_versioned_json,
)
from vision._torch import torch
from vision.config import FeatureConfig

__all__ = ["EXPORT_FORMAT", "EXPORT_VERSION", "export_onnx", "export_settings", "exported_backbone"]

log = logging.getLogger(__name__)

EXPORT_FORMAT = "robot-tutor.onnx-export"
#: Bumped whenever what is exported changes (invalidates every cached export).
EXPORT_VERSION = 1
OPSET = 17


class _FromPixels(torch.nn.Module):
    """uint8 (B, S, S, 3) pixels -> normalised float32 NCHW -> the backbone -> (B, D)."""

    def __init__(self, backbone: torch.nn.Module, mean: tuple[float, ...], std: tuple[float, ...]):
        super().__init__()
        self.backbone = backbone
        self.register_buffer("mean", torch.tensor(mean, dtype=torch.float32).view(1, 3, 1, 1))
        self.register_buffer("std", torch.tensor(std, dtype=torch.float32).view(1, 3, 1, 1))

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        x = (images.permute(0, 3, 1, 2).to(torch.float32) - self.mean) / self.std
        y = self.backbone(x)
        return y.mean(dim=(2, 3)) if y.ndim == 4 else y


def export_settings(config: FeatureConfig, backbone_id: str) -> dict:
    """Everything the exported graph depends on (its cache name is a digest of this)."""
    return {"export": EXPORT_VERSION, "backbone": backbone_id, "size": config.image_size,
            "mean": list(config.input_mean), "std": list(config.input_std), "opset": OPSET,
            "torch": torch.__version__}


def export_onnx(module: torch.nn.Module, config: FeatureConfig) -> bytes:
    """``module`` (float (B, 3, S, S) -> features) as an ONNX graph of uint8 pixels, in memory."""
    wrapper = _FromPixels(module, config.input_mean, config.input_std).eval()
    size = config.image_size
    example = torch.full((2, size, size, 3), 127, dtype=torch.uint8)
    buffer = io.BytesIO()
    with warnings.catch_warnings(), torch.inference_mode(False), torch.no_grad():
        # the exporter's deprecation notice, and its constant-folding notes on strided slices
        warnings.simplefilter("ignore")
        torch.onnx.export(wrapper, (example,), buffer, dynamo=False, opset_version=OPSET,
                          input_names=["images"], output_names=["features"],
                          dynamic_axes={"images": {0: "batch"}, "features": {0: "batch"}})
    return buffer.getvalue()


def exported_backbone(build: Callable[[], torch.nn.Module], config: FeatureConfig, backbone_id: str,
                      folder: str | Path | None) -> bytes:
    """The ONNX bytes of the backbone: the cached export in ``folder`` if it is intact, else a
    new export of ``build()`` (written there; ``folder=None`` or an unwritable one: memory only)."""
    settings = export_settings(config, backbone_id)
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:12]
    if folder is None:
        return export_onnx(build(), config)
    folder = Path(folder)
    name = f"{backbone_id}-{config.image_size}px-{digest}"
    model, meta = folder / f"{name}.onnx", folder / f"{name}.json"
    cached = _intact(model, meta, settings)
    if cached is not None:
        return cached
    from robotio.atomic import remove_leftovers
    from robotio.lock import StoreLock

    try:
        folder.mkdir(parents=True, exist_ok=True)
        with StoreLock(folder / ".export.lock", f"the backbone exports in {folder}", wait=True, quiet=True):
            cached = _intact(model, meta, settings)  # exported by another process while we waited
            if cached is not None:
                return cached
            remove_leftovers(folder)
            data = export_onnx(build(), config)
            atomic_write_bytes(model, data)
            write_versioned_json(meta, EXPORT_FORMAT, 1, {"settings": settings,
                                                          "sha256": hashlib.sha256(data).hexdigest()})
            log.info("exported %s to %s", backbone_id, model)
            return data
    except OSError as exc:
        log.warning("cannot cache the ONNX export in %s (%s); exporting in memory", folder, exc)
        return export_onnx(build(), config)


def _intact(model: Path, meta: Path, settings: dict) -> bytes | None:
    """The export's bytes if its index is readable, names these settings and matches its digest."""
    try:
        doc = read_versioned_json(meta, EXPORT_FORMAT, {1})
        data = model.read_bytes()
    except (FormatError, OSError):
        return None
    if doc.get("settings") != settings or doc.get("sha256") != hashlib.sha256(data).hexdigest():
        if meta.exists():
            log.warning("%s: does not match %s (corrupt or stale); exporting again", model, meta.name)
        return None
    return data
