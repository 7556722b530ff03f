"""NLU speed: utterances per second and per-utterance latency (p50, p99), plus held-out accuracy.

Utterances: every tutor turn of the corpus (with its context) and the held-out
phrasings of tests/nlu_heldout.py, parsed in rounds; each parse is timed alone.
Target (issue 5): >= 5,000 utterances/s and p99 < 1 ms on the 2-core CI machine.
The last line printed is a JSON object with the figures.

    .venv/bin/python benchmarks/nlu.py [--rounds N]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dialogue.acts import parse_acts  # noqa: E402
from dialogue.corpus import load_corpus  # noqa: E402
from dialogue.nlu import load_nlu  # noqa: E402
from tests.nlu_heldout import HELDOUT  # noqa: E402


def workload(nlu):
    items = []
    for dialogue in load_corpus(attributes=nlu.attributes):
        previous = ()
        for turn in dialogue.turns:
            if turn.speaker == "T":
                items.append((turn.text, previous))
            previous = turn.acts
    items += [(text, parse_acts(ctx)) for ctx, text, _ in HELDOUT]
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
        "python": platform.python_version(),
    }
    print(f"{result['utterances_per_s']:.0f} utterances/s, p50 {result['p50_ms']:.3f} ms, "
          f"p99 {result['p99_ms']:.3f} ms over {len(latencies)} parses; 10,000 characters: {long_ms:.1f} ms; "
          f"held-out accuracy {correct}/{len(HELDOUT)}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
