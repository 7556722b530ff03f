"""``python -m dialogue parse``: --context (text or JSON acts) and --nbest (JSON hypotheses in, one choice out)."""

from __future__ import annotations

import io
import json
import sys

from dialogue.__main__ import main


def run(argv, stdin=""):
    out, old_out, old_in = io.StringIO(), sys.stdout, sys.stdin
    sys.stdout = out
    sys.stdin = io.TextIOWrapper(io.BytesIO(stdin.encode()), encoding="utf-8")
    try:
        code = main(argv)
    finally:
        sys.stdout, sys.stdin = old_out, old_in
    return code, [line for line in out.getvalue().splitlines() if line]


def test_context_as_text_or_json():
    code, lines = run(["parse", "--context", "polar(color=red, shape=square)", "right colour, wrong shape"])
    assert code == 0 and lines == ["ack(color=red); reject(shape=square)"]
    context = json.dumps([{"act": "polar", "slots": {"color": "red", "shape": "square"}}])
    code, lines = run(["parse", "--json", "--context", context, "the shape is right"])
    assert json.loads(lines[0]) == [{"act": "ack", "slots": {"shape": "square"}}]


def test_bad_context_is_refused():
    code, _ = run(["parse", "--context", "[oops", "yes"])
    assert code == 2


def test_nbest_arguments_and_stdin():
    hyps = json.dumps([["it's a lime", 0.5], ["it's a line", 0.3], ["it's lime", 0.2]])
    code, lines = run(["parse", "--json", "--nbest", hyps, json.dumps([{"text": "hmm"}, "a stapler"])])
    assert code == 0
    first, second = map(json.loads, lines)
    assert first == {"acts": [{"act": "inform", "slots": {"obj": "lime"}}], "confidence": 0.7, "hypothesis": 0}
    assert second["acts"] == [{"act": "inform", "slots": {"obj": "stapler"}}] and second["hypothesis"] == 1
    code, lines = run(["parse", "--nbest", "--context", "polar(obj=apple)"], '[["yes", 0.4], ["no", 0.6]]\nnope\n')
    assert code == 1
    assert lines[0] == "reject()\t0.600\t1"
    assert "error" in json.loads(lines[1])
