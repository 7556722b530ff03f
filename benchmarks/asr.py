"""The offline recogniser on synthesised tutor speech (issue 17). Prints its figures; the last line is JSON.

The utterances (``tests/asr_utterances.yml``, 48 of them, written as a tutor would
speak, not taken from the grammar's examples) are spoken by espeak-ng in three voices
(en-us 150 wpm, en-gb 150, en-us+f3 140), decoded by :mod:`dialogue.asr`, and the best
n-best list goes through the NLU as the robot hears it (``parse_nbest`` with the
config's ``asr.min_confidence``: a less confident understanding is no understanding).
Reports word error rate (against the text, contractions expanded on both sides), NLU
act accuracy (the acts equal the annotation; also before the confidence floor, on the
best hypothesis alone, and on the utterances that are not word for word a tutor turn
of the corpus the recogniser's language model learned from), the confidences of
right and wrong understandings, and the real-time factor, beside the CPU model.
Target: act accuracy at least 85%. The recogniser is tuned on a separate DEV set
(``benchmarks/asr_dev_utterances.yml``, 69 utterances in other wording); the reported set is
never tuned on. Both are reported, per voice; ``--set test|dev`` runs one.

The recogniser's acoustic model is enrolled on the same three voices speaking the DEV set
(``recogniser/espeak-enrolment.txt``, :func:`dialogue.asr.enrol`): the figures are those of a
recogniser that has heard its speakers before, on sentences it has not heard. On the dev set
itself they are in-sample; ``--enrolment none`` measures the stock model, ``--enrolment FILE``
another enrolment (e.g. one fitted on half the dev set, to score the other half).

Run: .venv/bin/python benchmarks/asr.py [--set test|dev|both] [--enrolment none|FILE]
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


def _median(values: list[float]) -> float | None:
    return round(float(sorted(values)[len(values) // 2]), 4) if values else None


SETS = {"test": ROOT / "tests" / "asr_utterances.yml", "dev": ROOT / "benchmarks" / "asr_dev_utterances.yml"}


def evaluate(voices=None, which: str = "test", recogniser=None, keep=None) -> dict:
    from rapidfuzz.distance import Levenshtein

    from dialogue.acts import format_acts, parse_acts
    from dialogue.asr import RATE, Recogniser, corpus_sentences, speak, spoken_words
    from dialogue.config import Config
    from dialogue.nlu import load_nlu

    floor = Config().asr.min_confidence
    nlu = load_nlu(ROOT / "grammars", min_confidence=floor)
    in_corpus = set(corpus_sentences())
    language = nlu.grammar.language

    def clean(text: str) -> list[str]:
        out = []
        for w in text.lower().replace(",", " ").replace("?", " ").replace(".", " ").split():
            out.extend(language.contractions.get(w, w).split())
        return out

    utterances = yaml.safe_load(SETS[which].read_text())["utterances"]
    if keep is not None:  # only these utterances' positions (cross-validation's held-out half)
        utterances = [u for i, u in enumerate(utterances) if keep(i)]
    started = time.perf_counter()
    recogniser = recogniser or Recogniser(grammars=ROOT / "grammars")
    build_s = time.perf_counter() - started
    enrolment = None
    if recogniser.enrolment is not None:
        header = recogniser.enrolment_header
        where = Path(recogniser.enrolment).resolve()
        enrolment = {"file": str(where.relative_to(ROOT) if where.is_relative_to(ROOT) else where), "utterances": header["utterances"], "voices": header["voices"]}
    text_right = sum(tuple(nlu.parse(u["text"], parse_acts(u.get("context", "")))) == tuple(parse_acts(u["acts"]))
                     for u in utterances)
    per_voice: dict[str, list[int]] = {}
    chosen = [v for v in VOICES if voices is None or v[0] in voices]
    errors = words = right = total = right_top1 = right_any = 0
    unseen = unseen_right = 0
    confidences: dict[bool, list[float]] = {True: [], False: []}
    floors = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    by_floor = dict.fromkeys(floors, 0)
    misheard = dict.fromkeys(floors, 0)  # acts understood, and wrong: what could teach the robot a wrong label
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
            heard = nlu.parse_nbest(hyps, context, min_confidence=0.0) if hyps else None
            acts = heard.acts if heard is not None and heard.confidence >= floor else ()
            want = tuple(parse_acts(u["acts"]))
            ok = tuple(acts) == want
            right_any += heard is not None and tuple(heard.acts) == want
            if heard is not None:
                confidences[tuple(heard.acts) == want].append(heard.confidence)
            for f in floors:  # what each floor would have let through
                passed = tuple(heard.acts) if heard is not None and heard.confidence >= f else ()
                by_floor[f] += passed == want
                misheard[f] += bool(passed) and passed != want
            if " ".join(spoken_words(u["text"])) not in in_corpus:
                unseen += 1
                unseen_right += ok
            top1 = nlu.parse(hyps[0][0], context) if hyps else ()
            right_top1 += tuple(top1) == tuple(parse_acts(u["acts"]))
            ref, hyp = clean(u["text"]), clean(hyps[0][0] if hyps else "")
            errors += Levenshtein.distance(ref, hyp)
            words += len(ref)
            right += ok
            total += 1
            tally = per_voice.setdefault(voice, [0, 0])
            tally[0] += ok
            tally[1] += 1
            if not ok:
                misses.append(f"{voice}: {u['text']!r} -> {hyps[0][0] if hyps else ''!r} = {format_acts(acts)}")
    return {"set": which, "file": str(SETS[which].relative_to(ROOT)), "cpu": cpu_model(), "utterances": len(utterances),
            "enrolment": enrolment, "warps": list(recogniser.warps),
            "act_accuracy_of_the_text": round(text_right / len(utterances), 4),
            "act_accuracy_by_voice": {v: round(a / n, 4) for v, (a, n) in per_voice.items()}, "voices": [v for v, _ in chosen], "decoded": total,
            "wer": round(errors / words, 4), "act_accuracy": round(right / total, 4),
            "act_accuracy_top1": round(right_top1 / total, 4),
            "act_accuracy_without_floor": round(right_any / total, 4), "min_confidence": floor,
            "utterances_not_in_corpus": unseen // max(1, len(chosen)),
            "act_accuracy_not_in_corpus": round(unseen_right / unseen, 4) if unseen else None,
            "confidence_right_median": _median(confidences[True]),
            "confidence_wrong_median": _median(confidences[False]),
            "act_accuracy_by_floor": {str(f): round(n / total, 4) for f, n in by_floor.items()},
            "misunderstood_by_floor": {str(f): round(n / total, 4) for f, n in misheard.items()},
            "rtf": round(decode_s / audio_s, 4), "ms_per_utterance": round(1000 * decode_s / total, 1),
            "recogniser_build_s": round(build_s, 2), "target_act_accuracy": 0.85, "misses": misses}


def _report(figures: dict) -> None:
    print(f"[{figures['set']}: {figures['file']}] {figures['utterances']} tutor utterances x "
          f"{len(figures['voices'])} espeak-ng voices ({', '.join(figures['voices'])}): {figures['decoded']} decoded; "
          f"the NLU understands {figures['act_accuracy_of_the_text']:.1%} of their texts")
    print(f"WER {figures['wer']:.1%}; NLU act accuracy {figures['act_accuracy']:.1%} on the n-best list "
          f"with the confidence floor {figures['min_confidence']} ({figures['act_accuracy_without_floor']:.1%} "
          f"without it, {figures['act_accuracy_top1']:.1%} on the best hypothesis alone; target 85%); by voice "
          + ", ".join(f"{v} {a:.1%}" for v, a in figures["act_accuracy_by_voice"].items())
          + f"; {figures['act_accuracy_not_in_corpus']:.1%} on the {figures['utterances_not_in_corpus']} utterances "
          f"that are no tutor turn of the corpus; median confidence right {figures['confidence_right_median']}, "
          f"wrong {figures['confidence_wrong_median']}; "
          f"real-time factor {figures['rtf']:.3f} ({figures['ms_per_utterance']} ms/utterance); "
          f"recogniser built in {figures['recogniser_build_s']} s")
    print("with each confidence floor, understood right / understood wrong (the rest: not understood): " + ", ".join(
        f"{f}: {a:.1%} / {figures['misunderstood_by_floor'][f]:.1%}" for f, a in figures["act_accuracy_by_floor"].items()))
    enrolment = figures["enrolment"]
    print("acoustic model: " + ("stock en-us (no enrolment)" if enrolment is None else
                                f"enrolled ({enrolment['file']}: {enrolment['voices']} speaking "
                                f"{enrolment['utterances']})") + f"; frequency warps {figures['warps']}")
    for miss in figures["misses"][:10]:
        print("  miss:", miss)


def cross_validate() -> dict:
    """Dev-set act accuracy of an enrolment on sentences it has not heard: enrol on the even
    utterances, score the odd ones, and the other way round (the shipped enrolment heard them all)."""
    import tempfile

    from dialogue.asr import Recogniser, enrol

    utterances = yaml.safe_load(SETS["dev"].read_text())["utterances"]
    folds = []
    with tempfile.TemporaryDirectory(prefix="asr-cv-") as tmp:
        for fold in (0, 1):
            half = Path(tmp) / f"half{fold}.yml"
            half.write_text(yaml.safe_dump({"version": 1, "utterances": utterances[fold::2]}))
            out = enrol(half, out=Path(tmp) / f"enrolment{fold}.txt")
            recogniser = Recogniser(grammars=ROOT / "grammars", enrolment=out)
            figures = evaluate(which="dev", recogniser=recogniser, keep=lambda i, f=fold: i % 2 != f)
            figures["enrolment"]["file"] = f"the dev set's {'even' if fold == 0 else 'odd'} utterances"
            _report(figures)
            folds.append(figures)
    n = sum(f["decoded"] for f in folds)

    def mean(key, sub=None):
        return round(sum((f[key][sub] if sub else f[key]) * f["decoded"] for f in folds) / n, 4)

    out = {"set": "dev, two-fold cross-validated enrolment", "cpu": cpu_model(), "decoded": n,
           "wer": mean("wer"), "act_accuracy": mean("act_accuracy"), "min_confidence": folds[0]["min_confidence"],
           "act_accuracy_by_voice": {v: mean("act_accuracy_by_voice", v) for v in folds[0]["act_accuracy_by_voice"]},
           "act_accuracy_by_floor": {f: mean("act_accuracy_by_floor", f) for f in folds[0]["act_accuracy_by_floor"]},
           "misunderstood_by_floor": {f: mean("misunderstood_by_floor", f) for f in folds[0]["misunderstood_by_floor"]},
           "rtf": mean("rtf"), "folds": [{k: f[k] for k in ("decoded", "wer", "act_accuracy")} for f in folds]}
    print(f"cross-validated on the dev set: WER {out['wer']:.1%}, act accuracy {out['act_accuracy']:.1%} "
          f"(floor {out['min_confidence']}), understood wrong {out['misunderstood_by_floor'][str(out['min_confidence'])]:.1%}")
    print(json.dumps(out))
    return out


def main(argv=None) -> dict:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--set", choices=("test", "dev", "both"), default="both",
                        help="the reported set (tests/asr_utterances.yml), the tuning set "
                             "(benchmarks/asr_dev_utterances.yml) or both (default)")
    parser.add_argument("--enrolment", default="shipped", metavar="none|FILE",
                        help="the acoustic enrolment: the shipped one (default, recogniser/espeak-enrolment.txt), "
                             "'none' for the stock model, or an enrolment file")
    parser.add_argument("--cross-validate", action="store_true",
                        help="the dev set two-fold: enrol on half its utterances, score the other half (needs "
                             "Debian's sphinxtrain, sphinxbase-utils and pocketsphinx; the test set is not used)")
    args = parser.parse_args(argv)
    from dialogue.asr import Recogniser

    print(f"CPU: {cpu_model()}")
    if args.cross_validate:  # it builds its own recognisers, one per fold's enrolment
        return cross_validate()
    started = time.perf_counter()
    recogniser = Recogniser(grammars=ROOT / "grammars",
                            enrolment=None if args.enrolment == "none" else args.enrolment)
    build_s = round(time.perf_counter() - started, 2)
    sets = ("test", "dev") if args.set == "both" else (args.set,)
    results = {}
    for which in sets:
        figures = evaluate(which=which, recogniser=recogniser)
        figures["recogniser_build_s"] = build_s
        _report(figures)
        results[which] = figures
    out = dict(results[sets[0]])  # the reported set's figures at the top level, the others under their names
    out["misses"] = len(out["misses"])
    for which in sets[1:]:
        out[which] = {k: v for k, v in results[which].items() if k not in ("cpu", "misses", "target_act_accuracy")}
        out[which]["misses"] = len(results[which]["misses"])
    print(json.dumps(out))
    return results


if __name__ == "__main__":
    main()
