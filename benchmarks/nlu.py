"""NLU speed: utterances per second and per-utterance latency (p50, p99), plus held-out accuracy.

Utterances: every tutor turn of the corpus (with its context), the held-out
phrasings of tests/nlu_heldout.py and issue 14's family set (tests/nlu_families.py),
parsed in rounds; each parse is timed alone. Targets: >= 10,000 utterances/s
(issue 14; issue 5 asked 5,000) and p99 < 1 ms on the 2-core CI machine; on the
family set >= 95% exact acts, every family >= 90%. The CPU model is printed
beside the figures. The last line printed is a JSON object with the figures.

    .venv/bin/python benchmarks/nlu.py [--rounds N]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dialogue.acts import parse_acts  # noqa: E402
from dialogue.corpus import load_corpus  # noqa: E402
from dialogue.nlu import load_nlu  # noqa: E402
from tests.nlu_families import FAMILIES  # noqa: E402
from tests.nlu_heldout import HELDOUT  # noqa: E402


def cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    for line in out.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def workload(nlu):
    items = []
    for dialogue in load_corpus(attributes=nlu.attributes):
        previous = ()
        for turn in dialogue.turns:
            if turn.speaker == "T":
                items.append((turn.text, previous))
            previous = turn.acts
    items += [(text, parse_acts(ctx)) for ctx, text, _ in HELDOUT]
    items += [(text, parse_acts(ctx)) for rows in FAMILIES.values() for ctx, text, _ in rows]
    return items


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    start = time.perf_counter()
    nlu = load_nlu()
    load_s = time.perf_counter() - start
    items = workload(nlu)
    for text, context in items[:200]:  # warm-up
        nlu.parse(text, context)
    latencies = []
    clock = time.perf_counter
    wall_start = clock()
    for _ in range(args.rounds):
        for text, context in items:
            t0 = clock()
            nlu.parse(text, context)
            latencies.append(clock() - t0)
    wall = clock() - wall_start
    lat = np.array(latencies) * 1e3
    long_text = " ".join(text for text, _ in items)[:10_000]
    t0 = clock()
    nlu.parse(long_text)
    long_ms = (clock() - t0) * 1e3
    correct = sum(nlu.parse(text, parse_acts(ctx)) == parse_acts(want) for ctx, text, want in HELDOUT)
    families = {family: round(sum(nlu.parse(t, parse_acts(c)) == parse_acts(w) for c, t, w in rows) / len(rows), 4)
                for family, rows in FAMILIES.items()}
    family_rows = sum(len(rows) for rows in FAMILIES.values())
    family_right = sum(round(families[f] * len(rows)) for f, rows in FAMILIES.items())
    result = {
        "utterances": len(items),
        "rounds": args.rounds,
        "utterances_per_s": round(len(latencies) / wall, 1),
        "p50_ms": round(float(np.percentile(lat, 50)), 4),
        "p99_ms": round(float(np.percentile(lat, 99)), 4),
        "max_ms": round(float(lat.max()), 3),
        "ten_thousand_chars_ms": round(long_ms, 2),
        "grammar_load_s": round(load_s, 3),
        "heldout_accuracy": round(correct / len(HELDOUT), 4),
        "heldout_size": len(HELDOUT),
        "families_accuracy": round(family_right / family_rows, 4),
        "families_size": family_rows,
        "per_family": families,
        "cpu": cpu_model(),
        "python": platform.python_version(),
    }
    print(f"{result['utterances_per_s']:.0f} utterances/s, p50 {result['p50_ms']:.3f} ms, "
          f"p99 {result['p99_ms']:.3f} ms over {len(latencies)} parses; 10,000 characters: {long_ms:.1f} ms; "
          f"held-out accuracy {correct}/{len(HELDOUT)}; families {family_right}/{family_rows} "
          f"(lowest {min(families.values()):.0%}); CPU: {result['cpu']}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
