"""The corpus: the shipped files load, cover what the simulator needs, and bad files name their lines."""

from __future__ import annotations

import textwrap

import pytest

from dialogue.acts import Act, parse_acts
from dialogue.corpus import act_signature, load_corpus
from robotio import YamlError


@pytest.fixture(scope="module")
def corpus():
    return load_corpus()


def write(tmp_path, text, name="c.yml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_shipped_corpus_serves_the_simulator(corpus):
    assert len(corpus) >= 300
    assert {d.initiative for d in corpus} == {"tutor", "learner"}
    assert {d.learner_confidence for d in corpus} >= {"low", "high"}
    assert len(corpus.values("obj")) >= 51
    tutor, learner = corpus.signature_counts("T"), corpus.signature_counts("L")
    for signature in ["inform(obj)", "ack()", "reject()", "reject(); inform(obj)", "reject(obj); inform(obj)",
                      "ask()", "inform(color)", "inform(shape)", "polar(obj)"]:
        assert tutor[signature] > 0, signature
    for signature in ["ask()", "polar(obj)", "dont_know()", "ack(obj)", "listen()", "ask(attr=color)",
                      "ask(attr=shape)", "polar(color)", "inform(obj)"]:
        assert learner[signature] > 0, signature


def test_paper_tables_are_in_the_corpus(corpus):
    by_id = {d.id: d for d in corpus}
    table2b = by_id["table2b-high-confidence-stapler"]
    assert [t.speaker for t in table2b.turns] == ["L", "T", "L"]
    assert table2b.turns[1].acts == parse_acts("reject(obj=shampoo); inform(obj=stapler)")
    assert table2b.source.endswith("paper_tables.yml") and table2b.line > 0


def test_listen_turns_are_silent(corpus):
    listens = [t for _, t in corpus.turns("L") if t.is_listen]
    assert listens and all(t.text == "" for t in listens)


def test_yes_and_no_are_words_not_booleans(tmp_path):
    path = write(tmp_path, """\
        version: 1
        dialogues:
          - id: d
            truth: {obj: apple}
            initiative: learner
            learner_confidence: high
            turns:
              - L: is this an apple?
                acts: polar(obj=apple)
              - T: yes
                acts: ack()
              - L: no
                acts: reject()
    """)
    turns = load_corpus(path).dialogues[0].turns
    assert [t.text for t in turns[1:]] == ["yes", "no"]
    assert turns[1].line == 10


@pytest.mark.parametrize(("body", "message"), [
    ("      - T: hi\n        acts: infrom(obj=apple)\n", r"c.yml:9: .*unknown dialogue act 'infrom'"),
    ("      - X: hi\n        acts: greet()\n", r"c.yml:8: .*unknown key"),
    ("      - T: hi\n        L: hey\n        acts: greet()\n", r"c.yml:8: .*exactly one of"),
    ('      - L: "uh"\n        acts: listen()\n', r"c.yml:9: .*listen\(\) turn says nothing"),
    ("      - T: this is a pear\n        acts: inform(obj=pear)\n", r"c.yml:9: .*truth is obj=apple"),
    ("      - T: it is big\n        acts: inform(size=big)\n", r"c.yml:9: .*unknown attribute 'size'"),
])
def test_bad_turns_are_reported_with_file_and_line(tmp_path, body, message):
    path = tmp_path / "c.yml"
    path.write_text(textwrap.dedent("""\
        version: 1
        dialogues:
          - id: d
            truth: {obj: apple}
            initiative: tutor
            learner_confidence: low
            turns:
    """) + body)
    with pytest.raises(YamlError, match=message):
        load_corpus(path, attributes=("obj", "color", "shape"))


def test_all_problems_of_a_file_are_reported_and_ids_are_unique(tmp_path):
    write(tmp_path, """\
        version: 1
        dialogues:
          - id: same
            truth: {obj: apple}
            initiative: tutor
            turns:
              - T: an apple
                acts: inform(obj=apple)
          - id: broken
            truth: {obj: apple}
            initiative: sideways
            turns: []
    """, "a.yml")
    write(tmp_path, """\
        version: 1
        dialogues:
          - id: same
            truth: {obj: pear}
            initiative: tutor
            turns:
              - T: a pear
                acts: inform(obj=pear)
    """, "b.yml")
    with pytest.raises(YamlError) as info:
        load_corpus(tmp_path)
    text = str(info.value)
    assert "a.yml:11: dialogues.1.initiative" in text and "a.yml:12: dialogues.1.turns" in text
    (tmp_path / "a.yml").write_text((tmp_path / "a.yml").read_text().replace("sideways", "tutor").replace(
        "turns: []", "turns:\n      - T: an apple\n        acts: inform(obj=apple)"))
    with pytest.raises(YamlError, match=r"b.yml:3: dialogue id 'same' is already used at .*a.yml:3"):
        load_corpus(tmp_path)


def test_unsupported_version_and_empty_folder(tmp_path):
    with pytest.raises(YamlError, match="no corpus files"):
        load_corpus(tmp_path)
    write(tmp_path, "version: 2\ndialogues: []\n")
    with pytest.raises(YamlError, match="c.yml:1: version: .*unsupported corpus version 2"):
        load_corpus(tmp_path)


def test_signature_abstracts_values():
    assert act_signature((Act.of("inform", obj="apple", color="red"),)) == "inform(obj, color)"
    assert act_signature(parse_acts("reject(); inform(obj=lime)")) == "reject(); inform(obj)"


def test_generated_corpus_is_up_to_date():
    import corpora.generate as generate

    assert generate.main(["--check"]) == 0, "run python corpora/generate.py"
