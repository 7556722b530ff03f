"""Command-line entry points and the main job, run as a user would."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


def run(args, stdin=None, **kw):
    return subprocess.run([sys.executable, *args], input=stdin, capture_output=True, **kw)


@pytest.mark.parametrize("package", ["dialogue", "vision"])
def test_help(package):
    out = run(["-m", package, "--help"], text=True)
    assert out.returncode == 0
    assert f"python -m {package}" in out.stdout


def test_parse_prints_one_json_list_per_argument():
    out = run(["-m", "dialogue", "parse", "--json", "no, it's a lime", "hello"], text=True)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert len(lines) == 2
    for line in lines:
        acts = json.loads(line)
        assert isinstance(acts, list)
        assert all(set(a) == {"act", "slots"} for a in acts)


def test_parse_reads_stdin_line_by_line_in_order():
    data = "this is an apple\n\nyes\n\xff\nbye\n".encode().replace("\xff".encode(), b"\xff")
    out = run(["-m", "dialogue", "parse", "--json"], stdin=data)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.decode().splitlines()
    assert len(lines) == 5  # one output line per input line, the undecodable one included
    assert all(isinstance(json.loads(line), list) for line in lines)
    assert b"line 4 is not UTF-8" in out.stderr


def test_bad_config_is_one_clear_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("sarsa:\n  epsilonn: 0.2\n")
    out = run(["-m", "dialogue", "--config", str(bad), "parse", "hi"], text=True)
    assert out.returncode == 2
    assert f"{bad}:2: sarsa.epsilonn: unknown key" in out.stderr
    assert "Traceback" not in out.stderr


def session_log(folder):
    return [json.loads(line) for line in (folder / "log.jsonl").read_text().splitlines()]


def test_main_job_with_no_input_runs_the_simulated_tutor_and_the_robot_learns(root, tmp_path):
    out = run([str(root / "chat.py"), "--session", str(tmp_path), "--objects", "apple_1,banana_1,apple_2",
               "--views", "8"], stdin="", timeout=300, text=True)
    assert out.returncode == 0, out.stderr
    assert "[demo: the simulated tutor plays the tutor]" in out.stdout and "L: what is this?" in out.stdout
    closed = [line["outcome"] for line in session_log(tmp_path) if line.get("event") == "close"]
    assert [o["object"] for o in closed] == ["apple_1", "banana_1", "apple_2"]
    assert {o["learned"] for o in closed} >= {"apple", "banana"}  # taught by the simulated tutor, learned
    assert closed[2]["predicted"] == "apple"  # and the second apple is recognised


# The chat as a front end over the saved session (restart, cost, the lock, SIGKILL, a terminal):
# tests/test_chat.py.


def test_vision_never_imports_dialogue(root):
    code = "import sys, pkgutil, importlib, vision\n" \
           "for m in pkgutil.walk_packages(vision.__path__, 'vision.'):\n" \
           "    importlib.import_module(m.name)\n" \
           "print(any(k == 'dialogue' or k.startswith('dialogue.') for k in sys.modules))"
    out = run(["-c", code], text=True, cwd=root)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


#: The dialogue side's layers, bottom to top: a module imports only from its own layer or below.
DIALOGUE_LAYERS = [
    {"dialogue.acts", "dialogue.config", "dialogue.perception", "dialogue.cost", "dialogue.nlu", "dialogue.corpus",
     "dialogue.significance", "dialogue.tutor_rules", "dialogue.coherence"},
    {"dialogue.state", "dialogue.nlg", "dialogue.simulator", "dialogue.asr"},
    {"dialogue.policies"},
    {"dialogue.manager"},
    {"dialogue.robot"},
    {"dialogue.envs", "dialogue.session"},
    {"dialogue.training", "dialogue.monte_carlo", "dialogue.actors"},
    {"dialogue.experiment", "dialogue.policy_study"},
    {"dialogue.server", "dialogue.frontends", "dialogue.web"},
    {"dialogue.commands", "dialogue.__main__", "dialogue"},
]


def _layer(module: str) -> int | None:
    for level, names in enumerate(DIALOGUE_LAYERS):
        if any(module == n or module.startswith(n + ".") for n in names - {"dialogue"}):
            return level
    return len(DIALOGUE_LAYERS) - 1 if module == "dialogue" else None


def test_no_dialogue_import_runs_back_up(root):
    """Environments import policies, never the reverse; nothing imports a layer above its own."""
    import ast

    problems = []
    for path in sorted((root / "dialogue").rglob("*.py")):
        module = ".".join(path.relative_to(root).with_suffix("").parts).removesuffix(".__init__")
        level = _layer(module)
        assert level is not None, f"{module} has no layer in DIALOGUE_LAYERS"
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else []
            for name in names:
                target = _layer(name) if name.startswith("dialogue") else None
                if target is not None and target > level:
                    problems.append(f"{module} imports {name}")
    assert problems == []
