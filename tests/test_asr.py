"""The offline recogniser (dialogue/asr.py): its grammar comes from grammars/, it hears espeak-ng speech."""

from __future__ import annotations

import io
import json
import shutil
import subprocess
import sys
import wave

import numpy as np
import pytest

from dialogue.asr import AsrError, build_jsgf, read_wav, write_wav

needs_espeak = pytest.mark.skipif(shutil.which("espeak-ng") is None and "CI" not in __import__("os").environ,
                                  reason="espeak-ng is not installed (.ci/run installs it)")


def test_the_grammar_holds_every_value_the_nlu_knows_that_can_be_pronounced():
    from dialogue.nlu.grammar import load_grammar

    report = build_jsgf()
    grammar = load_grammar("grammars")
    for attribute in grammar.attributes.values():
        for value, forms in attribute.values.items():
            sayable = [f for f in forms if not set(f.split()) & set(report.unpronounceable)]
            assert sayable, f"{value}: no form can be said"
            assert any(f" {f} " in f" {report.jsgf} ".replace("|", " ") for f in sayable), value
    assert report.patterns > 100 and "it's" in report.words
    assert not report.dropped_patterns


def test_the_language_model_knows_how_tutors_word_their_turns():
    from dialogue.asr import build_lm, corpus_sentences

    turns = corpus_sentences()
    assert len(turns) > 100 and all(t == t.lower() and "," not in t for t in turns)
    arpa = build_lm()
    trigrams = arpa[arpa.index("\\3-grams:"):]
    words = max(turns, key=lambda t: len(t.split())).split()
    assert f"{words[0]} {words[1]} {words[2]}" in trigrams  # a corpus turn's words, in its order


def test_the_class_model_puts_every_form_where_tutors_say_values():
    from dialogue.asr import build_lm, delexicalise

    owner = {"coffee mug": "obj", "mug": "obj", "red": "color"}
    assert delexicalise("no it's a red coffee mug".split(), owner) == ("no", "it's", "a", "<color>", "<obj>")
    arpa = build_lm()
    trigrams = arpa[arpa.index("\\3-grams:"):]
    # "jotter" and "carafe" are in no corpus turn: the class model still puts them after "it's a"
    assert " it's a jotter\n" in trigrams and " it's a carafe\n" in trigrams
    assert " a apple\n" not in trigrams and " an notebook\n" not in trigrams  # articles agree with the form


def test_missing_pronunciations_come_from_the_lexicon_and_bad_ones_are_refused(tmp_path):
    from dialogue.asr import pronunciations
    from robotio.yamlfile import YamlError

    assert build_jsgf().unpronounceable == ()  # every word of the shipped grammars can be said
    assert pronunciations()["gluestick"] == "G L UW S T IH K"
    (tmp_path / "pronunciations.yml").write_text("version: 1\nwords:\n  kettle: K EH T AX L\n")
    with pytest.raises(YamlError, match=r"pronunciations.yml.*kettle: AX is not a phone"):
        pronunciations(tmp_path)


def test_the_shipped_enrolment_fits_the_installed_model_and_was_made_from_the_dev_set_only():
    from dialogue.asr import _model_dir, _s3_read, default_enrolment, load_enrolment

    enrolment = load_enrolment(default_enrolment())
    _, stock = _s3_read(_model_dir() / "means")
    assert enrolment.means.shape == stock.shape and (enrolment.means != stock).any()
    # made from the current dev set, never from the test set: a changed dev set needs a new enrolment
    utterances = enrolment.header["utterances"]
    assert utterances.startswith("benchmarks/asr_dev_utterances.yml") and "tests/" not in enrolment.header["made_by"]
    import hashlib
    from pathlib import Path

    assert hashlib.sha256(Path("benchmarks/asr_dev_utterances.yml").read_bytes()).hexdigest() in utterances


def test_bad_enrolment_files_are_refused_with_their_line(tmp_path):
    from dialogue.asr import default_enrolment, load_enrolment

    lines = default_enrolment().read_text().splitlines()
    data = lines.index("data:")
    head, rows = lines[: data + 1], lines[data + 1:]

    def refused(text: str, match: str) -> None:
        path = tmp_path / "enrolment.txt"
        path.write_text(text)
        with pytest.raises(AsrError, match=match):
            load_enrolment(path)

    refused("\n".join(head + [rows[0], "1 2 3 4"]), rf"enrolment.txt:{data + 3}: expected 3 indices and 13 changes")
    refused("\n".join(head + [rows[0], rows[0]]), r"given twice")
    refused("\n".join(head + ["0 0 999 " + " ".join(["0.1"] * 13)]), r"outside \(42, 3, 128\)")
    refused("\n".join(head + ["0 0 0 " + " ".join(["nan"] * 13)]), r"not a finite number")
    refused("\n".join(h.replace("model: ", "model: 00") for h in head) + "\n" + rows[0], r"another acoustic model")
    refused("\n".join(h for h in head if not h.startswith("voices")) + "\n" + rows[0], r"header lacks voices")
    refused("\n".join(head[:-1]), r"no 'data:' line")
    with pytest.raises(AsrError, match="no such enrolment file"):
        load_enrolment(tmp_path / "none.txt")


def test_transcripts_that_sound_the_same_are_one_hypothesis():
    from dialogue.asr import Recogniser

    small = Recogniser("#JSGF V1.0;\ngrammar t;\npublic <t> = i (don't | do not) (know | no);\n", enrolment=None)
    assert small._sound("i don't no") == small._sound("i don't know") != small._sound("i do not know")
    small._decode = lambda decoder, cmn, samples: [("i don't know", -0.1), ("i don't no", -0.11),
                                                     ("i do not know", -0.12)]
    hyps = small.transcribe(np.ones(1600, np.int16))
    assert [t for t, _ in hyps] == ["i don't know", "i do not know"]  # the best-scored spelling stands for both
    assert hyps[0][1] > 2 * hyps[1][1] and abs(sum(c for _, c in hyps) - 1) < 1e-3


def test_wav_input_is_checked():
    with pytest.raises(AsrError, match="not a PCM WAV"):
        read_wav(b"hello there")
    with pytest.raises(AsrError, match="no such file"):
        read_wav("/nonexistent.wav")
    buf = io.BytesIO()
    with wave.open(buf, "wb") as fh:  # 8 kHz stereo is converted, not refused
        fh.setnchannels(2)
        fh.setsampwidth(2)
        fh.setframerate(8000)
        fh.writeframes(np.zeros((800, 2), "<i2").tobytes())
    assert read_wav(buf.getvalue()).shape == (1600,)


@needs_espeak
def test_the_recogniser_hears_espeak_speech_and_the_cli_prints_json(tmp_path):
    from dialogue.asr import Recogniser, speak, transcribe

    small = Recogniser("#JSGF V1.0;\ngrammar t;\npublic <t> = (this | that | it) is (a | an) "
                       "(apple | lime | stapler | coffee mug) | yes | no | good job;\n")
    path = write_wav(tmp_path / "apple.wav", speak("this is an apple"))
    assert small.transcribe(path)[0][0] in ("this is an apple", "it is an apple", "that is an apple")
    assert small.transcribe(speak("good job", "en-us+f3", 140))[0][0] == "good job"
    hyps = transcribe(path)  # the shipped recogniser: how well it hears is benchmarks/asr.py's figure
    confidences = [c for _, c in hyps]
    assert hyps and all(0.0 <= c <= 1.0 for c in confidences)
    assert confidences == sorted(confidences, reverse=True) and sum(confidences) <= 1.0 + 1e-3  # posterior shares
    out = subprocess.run([sys.executable, "-m", "dialogue", "transcribe", "--json", str(path), str(path)],
                         capture_output=True, text=True, timeout=120)
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert out.returncode == 0 and len(rows) == 2 and rows[0][0]["transcript"] == hyps[0][0]


@pytest.mark.slow
@needs_espeak
def test_synthesised_tutor_utterances_are_understood():
    sys.path.insert(0, "benchmarks")
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_asr", "benchmarks/asr.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    figures = bench.evaluate(voices=("en-us",))
    assert figures["utterances"] >= 40
    assert figures["act_accuracy"] >= 0.8  # en-us, enrolled on the dev set (benchmarks/asr.py); the shipped floor


@needs_espeak
@pytest.mark.skipif(any(__import__("shutil").which(t, path="/usr/bin:/usr/lib/sphinxtrain") is None
                        for t in ("bw", "map_adapt", "sphinx_fe", "pocketsphinx_mdef_convert")),
                    reason="enrolment needs Debian's sphinxtrain, sphinxbase-utils and pocketsphinx")
def test_enrolment_fits_the_model_to_a_voice_and_the_recogniser_decodes_with_it(tmp_path):
    from dialogue.asr import Recogniser, enrol, load_enrolment, speak

    utterances = tmp_path / "enrol.yml"
    utterances.write_text("version: 1\nutterances:\n" + "".join(
        f"  - {{text: \"{t}\", acts: \"ack()\"}}\n" for t in ("this is a pear", "it's a stapler", "good job")))
    out = enrol(utterances, (("en-us", 150),), tmp_path / "enrolment.txt")
    enrolment = load_enrolment(out)
    assert enrolment.header["voices"] == "en-us 150 wpm" and "(3, sha256 " in enrolment.header["utterances"]
    assert out.read_text() == enrol(utterances, (("en-us", 150),), tmp_path / "again.txt").read_text()  # deterministic
    small = Recogniser("#JSGF V1.0;\ngrammar t;\npublic <t> = (this | it) is (a | an) (pear | stapler | apple);\n",
                       enrolment=out)
    assert small.transcribe(speak("this is an apple"))[0][0] == "this is an apple"
