"""Which runtime and precision run the CNN fastest on this CPU: measured once, remembered.

``features.runtime: auto`` and ``features.precision: auto`` are decided by speed, not by what
a library accepts. oneDNN reports bfloat16 as "supported" on any AVX-512 CPU and emulates it
there, at about 1.7x the float32 time (an Intel Xeon without AVX512-BF16: 2.1-2.2 s for one
object's 30 views against 1.29 s). So:

* bfloat16 is a candidate only where the CPU's own flags say it runs natively
  (``avx512_bf16`` or ``amx_bf16`` in ``/proc/cpuinfo``); without them "auto" is float32 at
  once, nothing measured. Where the flags are unknown (no ``/proc/cpuinfo``), oneDNN's
  answer admits it, and the measurement decides.
* The candidates (torch, plus ONNX Runtime and OpenVINO where installed and the backbone
  can be exported; bfloat16 on torch where admitted) each embed the same few images, after a
  warm-up, in interleaved rounds, and the fastest round of each counts (the least disturbed
  by whatever else shares the cores). The fastest float32 candidate wins; bfloat16 only if
  it is at least :data:`BFLOAT16_MARGIN` faster than that, so "auto" is never slower than
  float32 and gives up float32's exactness only for a clear gain.
* The choice is written to ``<cache>/runtimes/choices.json`` (versioned, atomic, one writer
  at a time), keyed by the CPU (model, family/model/stepping, a digest of its flags, the
  number of CPUs), the backbone's identity, the input size, batch size and threads, the
  candidates and the runtimes' versions. A new CPU, backbone or library version measures
  again; a damaged file is measured over.

The CPU probe and the measurement are arguments of :func:`choose`, so the decision can be
tested on a fake CPU with fake timings.
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from robotio.atomic import FormatError, read_versioned_json, write_versioned_json
from vision.config import FeatureConfig

__all__ = ["BFLOAT16_MARGIN", "CHOICES_FORMAT", "Candidate", "ChoiceStore", "CpuInfo", "Plan", "candidates",
           "choose", "installed_runtimes", "probe_cpu", "time_candidates"]

log = logging.getLogger(__name__)

CHOICES_FORMAT = "robot-tutor.backbone-choices"
#: bfloat16 must take at most this share of the fastest float32 time to be chosen (10% faster).
BFLOAT16_MARGIN = 0.9
#: The runtimes that run an exported (ONNX) backbone, by the package that provides each.
EXPORT_RUNTIMES = {"onnxruntime": "onnxruntime", "openvino": "openvino"}
#: The CPU flags of native bfloat16 arithmetic (x86: AVX512-BF16, AMX).
BFLOAT16_FLAGS = frozenset({"avx512_bf16", "amx_bf16"})

Candidate = tuple[str, str]  # (runtime, precision)


@dataclass(frozen=True)
class CpuInfo:
    """What the choice depends on: which CPU this is, and its instruction-set flags."""

    model: str
    signature: str  # vendor, family/model/stepping, flags digest, CPU count: the cache key
    flags: frozenset[str] | None  # None: unknown on this system
    onednn_bfloat16: bool = False  # oneDNN's own claim (true on any AVX-512 CPU: emulation counts)

    @property
    def bfloat16_native(self) -> bool:
        """Whether bfloat16 may be fast here: the flags say so (or, flags unknown, oneDNN does)."""
        if self.flags is None:
            return self.onednn_bfloat16
        return bool(self.flags & BFLOAT16_FLAGS)


def _onednn_bfloat16() -> bool:
    from vision._torch import torch

    return bool(torch.backends.mkldnn.is_available() and torch.ops.mkldnn._is_mkldnn_bf16_supported())


def probe_cpu(cpuinfo: str | Path = "/proc/cpuinfo") -> CpuInfo:
    """This machine's CPU, from ``/proc/cpuinfo`` (Linux); elsewhere the platform's name, flags unknown."""
    import platform

    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    fields: dict[str, str] = {}
    try:
        with open(cpuinfo, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if not line.strip():
                    break  # the first processor's block describes them all
                key, _, value = line.partition(":")
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        fields = {}
    flag_text = fields.get("flags") or fields.get("Features")  # x86 / ARM
    flags = frozenset(flag_text.split()) if flag_text is not None else None
    model = fields.get("model name") or fields.get("Hardware") or platform.processor() or platform.machine()
    ident = "/".join(fields.get(k, "?") for k in ("vendor_id", "cpu family", "model", "stepping"))
    digest = hashlib.sha256(" ".join(sorted(flags)).encode()).hexdigest()[:12] if flags is not None else "unknown"
    signature = f"{model} ({ident}, flags {digest}, {cpus} CPUs)"
    onednn = _onednn_bfloat16() if flags is None else False  # only asked where the flags cannot answer
    return CpuInfo(model=model, signature=signature, flags=flags, onednn_bfloat16=onednn)


def installed_runtimes() -> dict[str, str]:
    """The export runtimes whose package is installed, with its version (nothing is imported)."""
    found = {}
    for runtime, package in EXPORT_RUNTIMES.items():
        try:
            found[runtime] = metadata.version(package)
        except metadata.PackageNotFoundError:
            continue
    return found


def candidates(config: FeatureConfig, cpu: CpuInfo, exportable: bool,
               installed: dict[str, str] | None = None) -> list[Candidate]:
    """The (runtime, precision) pairs ``config`` allows here, torch float32 first."""
    installed = installed_runtimes() if installed is None else installed
    if config.runtime == "auto":
        runtimes = ["torch"] + ([r for r in EXPORT_RUNTIMES if r in installed] if exportable else [])
    else:
        if config.runtime != "torch":
            if not exportable:
                raise ValueError(f"runtime {config.runtime!r} runs the exported default backbone only; "
                                 "this backbone runs on runtime 'torch' (or 'auto')")
            if config.runtime not in installed:
                raise ValueError(f"runtime {config.runtime!r} is not installed "
                                 f"(pip install {EXPORT_RUNTIMES[config.runtime]}), or use runtime 'auto'")
        runtimes = [config.runtime]
    if config.precision == "auto":
        precisions = ["float32"] + (["bfloat16"] if cpu.bfloat16_native and "torch" in runtimes else [])
    else:
        precisions = [config.precision]
    pairs = [(r, p) for p in precisions for r in runtimes if p == "float32" or r == "torch"]
    if not pairs:  # bfloat16 asked of an export runtime (FeatureConfig refuses it too)
        raise ValueError(f"precision {config.precision!r} runs on the torch runtime only, "
                         f"not on runtime {config.runtime!r}")
    return pairs


@dataclass(frozen=True)
class Plan:
    """The runtime and precision chosen, and the timings they were chosen by (None: no choice to make)."""

    runtime: str
    precision: str
    seconds: dict[str, float] | None = None


def pick(timings: dict[Candidate, float]) -> Candidate:
    """The fastest float32 candidate, or bfloat16 where it beats that by the margin."""
    float32 = {c: t for c, t in timings.items() if c[1] == "float32"}
    best = min(float32, key=float32.__getitem__) if float32 else min(timings, key=timings.__getitem__)
    for cand, seconds in sorted(timings.items(), key=lambda item: item[1]):
        if cand[1] != "float32" and float32 and seconds <= BFLOAT16_MARGIN * float32[best]:
            return cand
    return best


class ChoiceStore:
    """``<folder>/choices.json``: measured choices by key; one writer at a time."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.path = self.folder / "choices.json"

    def _read(self) -> dict:
        try:
            return dict(read_versioned_json(self.path, CHOICES_FORMAT, {1}).get("choices", {}))
        except FormatError as exc:
            if self.path.exists():
                log.warning("%s: unreadable (%s); measuring again", self.path, exc)
            return {}

    def get(self, key: str, pairs: Sequence[Candidate]) -> Plan | None:
        """The plan stored under ``key``, if it is one of ``pairs`` (else None: measure again)."""
        entry = self._read().get(key)
        try:
            plan = Plan(str(entry["runtime"]), str(entry["precision"]), dict(entry.get("seconds") or {}))
        except (TypeError, KeyError):
            return None
        return plan if (plan.runtime, plan.precision) in pairs else None

    def lock(self):
        from robotio.lock import StoreLock

        self.folder.mkdir(parents=True, exist_ok=True)
        return StoreLock(self.folder / ".choices.lock", f"the runtime choices {self.path}", wait=True, quiet=True)

    def put(self, key: str, plan: Plan) -> None:
        choices = self._read()
        choices[key] = {"runtime": plan.runtime, "precision": plan.precision, "seconds": plan.seconds,
                        "measured": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        write_versioned_json(self.path, CHOICES_FORMAT, 1, {"choices": choices})


def choice_key(config: FeatureConfig, backbone_id: str, cpu: CpuInfo, pairs: Sequence[Candidate],
               installed: dict[str, str]) -> str:
    from vision._torch import torch

    versions = ", ".join([f"torch {torch.__version__}"] + [f"{r} {v}" for r, v in sorted(installed.items())
                                                             if any(c[0] == r for c in pairs)])
    names = " ".join(f"{r}/{p}" for r, p in pairs)
    return (f"{cpu.signature} | {backbone_id} | {config.image_size}px batch {config.batch_size} "
            f"threads {config.threads} | {names} | {versions}")


def choose(config: FeatureConfig, backbone_id: str, *, exportable: bool, folder: str | Path | None,
           cpu: CpuInfo | None = None, measure: Callable[[list[Candidate]], dict[Candidate, float]] | None,
           installed: dict[str, str] | None = None) -> Plan | None:
    """The runtime and precision to run ``config``'s backbone with here.

    Settled at once where there is nothing to choose; else the stored measurement for this
    CPU and backbone, or a new one by ``measure`` (candidates -> seconds), stored in
    ``folder`` (None: not stored). ``measure=None`` returns None where a measurement is
    needed (a caller that cannot build the network).
    """
    cpu = cpu or probe_cpu()
    installed = installed_runtimes() if installed is None else installed
    pairs = candidates(config, cpu, exportable, installed)
    if len(pairs) == 1:
        return Plan(*pairs[0])
    key = choice_key(config, backbone_id, cpu, pairs, installed)
    store = ChoiceStore(folder) if folder is not None else None
    stored = store.get(key, pairs) if store is not None else None
    if stored is not None:
        return stored
    if measure is None:
        return None
    if store is None:
        return _measured(pairs, measure)
    try:
        with store.lock():
            stored = store.get(key, pairs)  # another process may have measured while we waited
            if stored is not None:
                return stored
            plan = _measured(pairs, measure)
            store.put(key, plan)
            return plan
    except OSError as exc:  # a read-only cache: measure every time, say so once
        log.warning("cannot store the runtime choice in %s (%s)", folder, exc)
        return _measured(pairs, measure)


def _measured(pairs: list[Candidate], measure: Callable[[list[Candidate]], dict[Candidate, float]]) -> Plan:
    timings = measure(pairs)
    runtime, precision = pick(timings)
    seconds = {f"{r}/{p}": round(t, 4) for (r, p), t in timings.items()}
    log.info("CNN runtime chosen by measurement: %s/%s %s", runtime, precision, seconds)
    return Plan(runtime, precision, seconds)


def time_candidates(runs: dict[Candidate, Callable[[], object]], rounds: int = 3) -> dict[Candidate, float]:
    """Each candidate's fastest of ``rounds`` interleaved timed runs, after one warm-up run each."""
    for run in runs.values():
        run()
    best = {cand: float("inf") for cand in runs}
    for _ in range(rounds):
        for cand, run in runs.items():
            start = time.perf_counter()
            run()
            best[cand] = min(best[cand], time.perf_counter() - start)
    return best
