"""Options and helpers shared by the vision verbs (not a verb: the name starts with _)."""

from __future__ import annotations

import argparse
from pathlib import Path

from vision.commands._checks import check_feature_options
from vision.config import FeatureConfig

__all__ = ["add_feature_options", "add_wait_option", "feature_config", "memory_lock", "report_skipped"]


def add_wait_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--wait", action="store_true",
                        help="wait for another program writing the same memory (default: refuse at once)")


def memory_lock(memory: Path, wait: bool = False):
    """The memory file's writer lock (``.<name>.lock`` beside it), held from load to save, so
    two writers never lose each other's lessons: the second is refused, naming the first."""
    from robotio.atomic import remove_leftovers
    from robotio.lock import StoreLock

    target = memory / "eyes.npz" if memory.is_dir() else memory
    if not target.parent.is_dir():
        raise ValueError(f"{memory}: folder {target.parent} does not exist")
    lock = StoreLock(target.parent / f".{target.name}.lock", f"the memory {memory}", wait=wait)
    lock.acquire()
    remove_leftovers(target.parent)  # temporary files of killed saves
    return lock


def add_feature_options(parser: argparse.ArgumentParser) -> None:
    defaults = FeatureConfig()
    group = parser.add_argument_group("CNN features")
    group.add_argument("--backbone", default=defaults.backbone,
                       help="'efficientnet-lite0' (default) or a TorchScript file mapping (B,3,S,S) to (B,D)")
    group.add_argument("--image-size", type=int, default=defaults.image_size, help="CNN input side (pixels)")
    group.add_argument("--batch-size", type=int, default=defaults.batch_size, help="images per forward pass")
    group.add_argument("--threads", type=int, default=defaults.threads, help="CPU threads for the CNN (batches side by side)")
    group.add_argument("--precision", choices=("auto", "float32", "bfloat16"), default=defaults.precision,
                       help="CNN arithmetic (default auto: bfloat16 only where the CPU has it natively and it "
                            "measured faster, else float32)")
    group.add_argument("--runtime", choices=("auto", "torch", "onnxruntime", "openvino"), default=defaults.runtime,
                       help="what runs the CNN (default auto: the fastest here, measured once and remembered)")


def feature_config(args: argparse.Namespace) -> FeatureConfig:
    """The CNN options, checked (a bad one named by its flag); a backbone file by its full path."""
    config = check_feature_options(args)
    if config.backbone != FeatureConfig().backbone:
        config = config.model_copy(update={"backbone": str(Path(config.backbone).resolve())})
    return config


def report_skipped(args: argparse.Namespace, skipped) -> None:
    """The verb's one warning line for views skipped as unreadable (see robotio.cli.warn_skipped)."""
    from robotio.cli import warn_skipped

    warn_skipped(" ".join(["python -m vision", *([args.verb] if getattr(args, "verb", None) else [])]), skipped)
