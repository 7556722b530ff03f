"""The offline recogniser on synthesised tutor speech (issue 17). Prints its figures; the last line is JSON.

The utterances (``tests/asr_utterances.yml``, 48 of them, written as a tutor would
speak, not taken from the grammar's examples) are spoken by espeak-ng in three voices
(en-us 150 wpm, en-gb 150, en-us+f3 140), decoded by :mod:`dialogue.asr`, and the best
hypothesis goes through the NLU (the n-best list, as the robot hears it). Reports word
error rate (against the text, contractions expanded on both sides), NLU act accuracy
(the acts equal the annotation) and the real-time factor, beside the CPU model.
Target: act accuracy at least 85%.

Run: .venv/bin/python benchmarks/asr.py
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dialogue.experiment import cpu_model  # noqa: E402

VOICES = (("en-us", 150), ("en-gb", 150), ("en-us+f3", 140))


def _words(text: str, cleaner) -> list[str]:
    return " ".join(cleaner(text)).split()


def evaluate(voices=None) -> dict:
    from rapidfuzz.distance import Levenshtein

    from dialogue.acts import format_acts, parse_acts
    from dialogue.asr import RATE, Recogniser, speak
    from dialogue.nlu import load_nlu

    nlu = load_nlu(ROOT / "grammars")
    language = nlu.grammar.language

    def clean(text: str) -> list[str]:
        out = []
        for w in text.lower().replace(",", " ").replace("?", " ").replace(".", " ").split():
            out.extend(language.contractions.get(w, w).split())
        return out

    utterances = yaml.safe_load((ROOT / "tests" / "asr_utterances.yml").read_text())["utterances"]
    started = time.perf_counter()
    recogniser = Recogniser(grammars=ROOT / "grammars")
    build_s = time.perf_counter() - started
    chosen = [v for v in VOICES if voices is None or v[0] in voices]
    errors = words = right = total = right_top1 = 0
    audio_s = decode_s = 0.0
    misses = []
    for voice, wpm in chosen:
        for u in utterances:
            samples = speak(u["text"], voice, wpm)
            t = time.perf_counter()
            hyps = recogniser.transcribe(samples)
            decode_s += time.perf_counter() - t
            audio_s += len(samples) / RATE
            context = parse_acts(u.get("context", ""))
            acts = nlu.parse_nbest(hyps, context).acts if hyps else ()
            ok = tuple(acts) == tuple(parse_acts(u["acts"]))
            top1 = nlu.parse(hyps[0][0], context) if hyps else ()
            right_top1 += tuple(top1) == tuple(parse_acts(u["acts"]))
            ref, hyp = clean(u["text"]), clean(hyps[0][0] if hyps else "")
            errors += Levenshtein.distance(ref, hyp)
            words += len(ref)
            right += ok
            total += 1
            if not ok:
                misses.append(f"{voice}: {u['text']!r} -> {hyps[0][0] if hyps else ''!r} = {format_acts(acts)}")
    return {"cpu": cpu_model(), "utterances": len(utterances), "voices": [v for v, _ in chosen], "decoded": total,
            "wer": round(errors / words, 4), "act_accuracy": round(right / total, 4),
            "act_accuracy_top1": round(right_top1 / total, 4),
            "rtf": round(decode_s / audio_s, 4), "ms_per_utterance": round(1000 * decode_s / total, 1),
            "recogniser_build_s": round(build_s, 2), "target_act_accuracy": 0.85, "misses": misses}


def main() -> dict:
    figures = evaluate()
    print(f"CPU: {figures['cpu']}")
    print(f"{figures['utterances']} tutor utterances x {len(figures['voices'])} espeak-ng voices "
          f"({', '.join(figures['voices'])}): {figures['decoded']} decoded")
    print(f"WER {figures['wer']:.1%}; NLU act accuracy {figures['act_accuracy']:.1%} on the n-best list "
          f"({figures['act_accuracy_top1']:.1%} on the best hypothesis alone; target 85%); "
          f"real-time factor {figures['rtf']:.3f} ({figures['ms_per_utterance']} ms/utterance); "
          f"recogniser built in {figures['recogniser_build_s']} s")
    for miss in figures["misses"][:10]:
        print("  miss:", miss)
    out = dict(figures)
    out["misses"] = len(figures["misses"])
    print(json.dumps(out))
    return figures


if __name__ == "__main__":
    main()
