"""Options and helpers shared by the vision verbs (not a verb: the name starts with _)."""

from __future__ import annotations

import argparse
from pathlib import Path

from vision.config import FeatureConfig

__all__ = ["add_feature_options", "feature_config"]


def add_feature_options(parser: argparse.ArgumentParser) -> None:
    defaults = FeatureConfig()
    group = parser.add_argument_group("CNN features")
    group.add_argument("--backbone", default=defaults.backbone,
                       help="'efficientnet-lite0' (default) or a TorchScript file mapping (B,3,S,S) to (B,D)")
    group.add_argument("--image-size", type=int, default=defaults.image_size, help="CNN input side (pixels)")
    group.add_argument("--batch-size", type=int, default=defaults.batch_size, help="images per forward pass")
    group.add_argument("--threads", type=int, default=defaults.threads, help="CPU threads for the CNN (batches side by side)")
    group.add_argument("--precision", choices=("auto", "float32", "bfloat16"), default=defaults.precision,
                       help="CNN arithmetic (default auto: bfloat16 where the CPU runs it natively)")


def feature_config(args: argparse.Namespace) -> FeatureConfig:
    backbone = args.backbone
    if backbone != FeatureConfig().backbone:
        backbone = str(Path(backbone).resolve())
    return FeatureConfig(backbone=backbone, image_size=args.image_size, batch_size=args.batch_size,
                         threads=args.threads, precision=args.precision)
