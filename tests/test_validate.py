"""``python -m dialogue validate``: the shipped files are clean; each kind of problem is named with file:line."""

from __future__ import annotations

import shutil

import pytest

from dialogue.__main__ import main


@pytest.fixture
def copy(tmp_path, root):
    """Editable copies of the grammars, templates and a small corpus."""
    for name in ("grammars", "templates"):
        shutil.copytree(root / name, tmp_path / name)
    (tmp_path / "corpora").mkdir()
    shutil.copy(root / "corpora" / "paper_tables.yml", tmp_path / "corpora")
    return tmp_path


def validate(folder, capsys):
    code = main(["validate", "--grammars", str(folder / "grammars"), "--templates", str(folder / "templates"),
                 "--corpora", str(folder / "corpora")])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def edit(path, old, new):
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


def line_number(path, needle):
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if needle in line:
            return number
    raise AssertionError(needle)


def test_shipped_files_validate_clean(capsys):
    code = main(["validate"])
    out, err = capsys.readouterr()
    assert code == 0, out
    assert out == "" and err.startswith("ok: 0 problem(s)")


def test_copies_validate_clean(copy, capsys):
    code, out, _ = validate(copy, capsys)
    assert code == 0, out


def test_schema_error(copy, capsys):
    path = copy / "grammars" / "language.yml"
    edit(path, "fuzzy:\n", "fuzzy:\n  max_edit: 3\n")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert f"language.yml:{line_number(path, 'max_edit:')}: fuzzy.max_edit: unknown key" in out


def test_corpus_utterance_that_does_not_parse_to_its_acts(copy, capsys):
    path = copy / "corpora" / "paper_tables.yml"
    edit(path, "      - T: an apple\n        acts: inform(obj=apple)", "      - T: a pear\n        acts: inform(obj=apple)")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert (f"paper_tables.yml:{line_number(path, 'T: a pear')}: table2a-low-confidence-apple: 'a pear' is "
            "understood as 'inform(obj=pear)', annotated 'inform(obj=apple)'") in out


def test_learner_act_without_templates(copy, capsys):
    path = copy / "templates" / "learner.yml"
    edit(path, "  ask(attr=shape):", "  unused_key_removed(attr=shape):")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert "learner.yml: learner act ask(attr=shape) has no template" in out
    assert "unknown dialogue act 'unused_key_removed'" in out


def test_template_slot_that_does_not_exist(copy, capsys):
    path = copy / "templates" / "learner.yml"
    edit(path, "    - is it {color}?", "    - is it {colour}?")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert (f"learner.yml:{line_number(path, '{colour}')}: templates.polar(color): template 'is it {{colour}}?' "
            "uses slot {colour}, which polar(color) does not have") in out


def test_template_the_nlu_misunderstands(copy, capsys):
    path = copy / "templates" / "tutor.yml"
    edit(path, "    - nope\n", "    - nope\n    - maybe\n")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert f"tutor.yml:{line_number(path, '- maybe')}: template 'maybe' for reject()" in out


def test_vocabulary_form_claimed_by_two_values(copy, capsys):
    path = copy / "grammars" / "vocabulary.yml"
    edit(path, "lime: [lime, limes]", "lime: [lime, limes, lemon]")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert (f"vocabulary.yml:{line_number(path, 'lime: [lime')}: obj: form 'lemon' is claimed by two values, "
            "'lemon' and 'lime'") in out


def test_bad_pattern_and_unknown_slot(copy, capsys):
    path = copy / "grammars" / "intents.yml"
    edit(path, "      - the answer is {value}", "      - the answer is {colour} (or")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert f"intents.yml:{line_number(path, 'the answer is')}: pattern 'the answer is {{colour}} (or': " in out


def test_broken_yaml_is_reported_not_raised(copy, capsys):
    (copy / "corpora" / "broken.yml").write_text("version: 1\ndialogues: [\n")
    code, out, _ = validate(copy, capsys)
    assert code == 1 and "broken.yml:3: YAML syntax error" in out


def test_stats_shows_act_and_template_frequencies(capsys):
    import json

    assert main(["stats", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    learner = data["speakers"]["learner"]
    assert data["dialogues"] >= 300 and learner["acts"]["polar"] > 0
    polar = [row for row in learner["templates"] if row["signature"] == "polar(obj)"]
    assert sum(row["probability"] for row in polar) == pytest.approx(1.0, abs=1e-3)
    assert sum(row["count"] for row in polar) > 0
    assert main(["stats", "--speaker", "tutor"]) == 0
    out = capsys.readouterr().out
    assert "== tutor" in out and "templates (corpus count, selection probability):" in out


def test_corpus_tutor_turn_that_breaks_the_coherence_table(copy, capsys):
    path = copy / "corpora" / "paper_tables.yml"
    # "good job" to a learner whose guess the tutor has just rejected, and that only listened since
    edit(path, "      - L: so what is it?\n        acts: ask()\n      - T: an apple.\n        acts: inform(obj=apple)",
         '      - L: ""\n        acts: listen()\n      - T: good job.\n        acts: ack()')
    code, out, _ = validate(copy, capsys)
    assert code == 1
    lines = path.read_text().splitlines()
    start = line_number(path, "id: table1b")
    line = next(n for n, text in enumerate(lines, start=1) if n > start and "T: good job." in text)
    assert (f"paper_tables.yml:{line}: table1b-learner-initiative-apple: tutor turn 'good job.' breaks the "
            "coherence rule(s) confirm-only-a-right-guess") in out, out


def test_a_broken_coherence_table_is_named_with_its_line(copy, capsys, root):
    (copy / "corpora" / "coherence").mkdir()
    table = copy / "corpora" / "coherence" / "tutor.yml"
    shutil.copy(root / "corpora" / "coherence" / "tutor.yml", table)
    code, out, _ = validate(copy, capsys)
    assert code == 0, out
    edit(table, "    acts: [greet]\n", "    acts: [greeting]\n")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert f"tutor.yml:{line_number(table, 'acts: [greeting]')}: rules.6.acts: Value error, unknown tutor act 'greeting'" in out


def test_a_broken_learner_coherence_file_is_named_with_its_line(copy, capsys, root, monkeypatch):
    import dialogue.policies.control as control

    rules = copy / "coherence.yaml"
    shutil.copy(root / "policies" / "coherence.yaml", rules)
    monkeypatch.setattr(control, "coherence_path", lambda: rules)
    edit(rules, "  polar: [listen, wh]\n", "  polar: [listen, shrug]\n")
    code, out, _ = validate(copy, capsys)
    assert code == 1
    assert f"coherence.yaml:{line_number(rules, 'not_an_answer:')}: not_an_answer: " in out and "['shrug']" in out
