"""``stats``: what the corpus says, and how often: acts, act signatures, templates.

The NLG draws each template with probability proportional to its corpus count
(plus smoothing); this shows those counts and probabilities, the act and
signature frequencies per speaker (what the n-gram simulator learns from), the
mix of dialogues (initiative, learner confidence, objects), and the corpus
utterances no template matches (candidates for new templates).
"""

from __future__ import annotations

import argparse
import json
import sys

HELP = "show act, signature and template frequencies in the corpus"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--corpora", metavar="PATH", help="corpus folder or file (default: from the configuration)")
    parser.add_argument("--speaker", choices=("learner", "tutor", "both"), default="both")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of tables")


def collect(corpus, nlgs: dict) -> dict:
    """The statistics as plain data (the ``--json`` output)."""
    from collections import Counter

    from dialogue.nlg import SPEAKER_CODES, template_frequencies

    out: dict = {
        "dialogues": len(corpus),
        "turns": sum(len(d.turns) for d in corpus),
        "initiative": dict(Counter(d.initiative for d in corpus)),
        "learner_confidence": dict(Counter(str(d.learner_confidence) for d in corpus)),
        "objects": len(corpus.values("obj")),
        "speakers": {},
    }
    for speaker, nlg in nlgs.items():
        code = SPEAKER_CODES[speaker]
        out["speakers"][speaker] = {
            "acts": dict(corpus.act_counts(code).most_common()),
            "signatures": dict(corpus.signature_counts(code).most_common()),
            "templates": [
                {"signature": sig, "template": t.text, "count": t.count, "probability": round(p, 4),
                 "after": list(t.after)}
                for sig, t, p in template_frequencies(nlg)
            ],
            "unmatched": [{"signature": sig, "text": text} for sig, text in nlg.unmatched],
        }
    return out


def run(args: argparse.Namespace, config) -> int:
    from pathlib import Path

    from dialogue.corpus import load_corpus
    from dialogue.nlg import load_nlg
    from dialogue.nlu import load_nlu

    nlu = load_nlu(config.paths.resolve("grammars"))
    corpus = load_corpus(Path(args.corpora) if args.corpora else config.paths.resolve("corpora"), nlu.attributes)
    speakers = ("learner", "tutor") if args.speaker == "both" else (args.speaker,)
    nlgs = {s: load_nlg(config.paths.resolve("templates"), corpus, s, nlu) for s in speakers}
    data = collect(corpus, nlgs)
    if args.json:
        print(json.dumps(data, indent=1))
        return 0
    out = sys.stdout
    out.write(f"{data['dialogues']} dialogues, {data['turns']} turns, {data['objects']} objects; "
              f"initiative {_pairs(data['initiative'])}; learner confidence {_pairs(data['learner_confidence'])}\n")
    for speaker, info in data["speakers"].items():
        out.write(f"\n== {speaker}\nacts:\n")
        for name, n in info["acts"].items():
            out.write(f"  {n:6d}  {name}\n")
        out.write("act signatures (turns):\n")
        for name, n in info["signatures"].items():
            out.write(f"  {n:6d}  {name}\n")
        out.write("templates (corpus count, selection probability):\n")
        current = None
        for row in info["templates"]:
            if row["signature"] != current:
                current = row["signature"]
                out.write(f"  {current}\n")
            context = f"   (after {', '.join(row['after'])})" if row["after"] else ""
            out.write(f"    {row['count']:5d}  {row['probability']:.3f}  {row['template']}{context}\n")
        if info["unmatched"]:
            out.write(f"corpus utterances matching no template ({len(info['unmatched'])}):\n")
            for row in info["unmatched"][:20]:
                out.write(f"    {row['signature']}: {row['text']!r}\n")
            if len(info["unmatched"]) > 20:
                out.write(f"    ... and {len(info['unmatched']) - 20} more (--json lists all)\n")
    return 0


def _pairs(counts: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
