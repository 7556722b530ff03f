"""Atomic, versioned files: a kill mid-write never leaves a broken file."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from robotio.atomic import (
    FormatError,
    atomic_write_npz,
    atomic_write_text,
    read_npz,
    read_versioned_json,
    write_versioned_json,
)


def test_versioned_round_trip(tmp_path):
    path = tmp_path / "m.json"
    write_versioned_json(path, "test-memory", 2, {"weights": [1, 2]})
    assert read_versioned_json(path, "test-memory", {1, 2})["weights"] == [1, 2]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ('{"format": "other", "version": 1}', "format is 'other'"),
        ('{"format": "test-memory", "version": 9}', "version 9 is not supported"),
        ('{"format": "test-memory", "vers', "corrupt JSON"),
        ("[1, 2]", "expected a JSON object"),
    ],
)
def test_wrong_or_corrupt_files_are_refused(tmp_path, content, message):
    path = tmp_path / "m.json"
    path.write_text(content)
    with pytest.raises(FormatError, match=message):
        read_versioned_json(path, "test-memory", {1})


def test_nan_is_refused_at_write_time(tmp_path):
    with pytest.raises(ValueError):
        write_versioned_json(tmp_path / "m.json", "f", 1, {"x": float("nan")})
    assert not (tmp_path / "m.json").exists()


def test_kill_during_writes_leaves_old_or_new_file(tmp_path):
    """SIGKILL a process that rewrites a file in a loop: the file always parses."""
    path = tmp_path / "memory.json"
    atomic_write_text(path, json.dumps({"n": -1, "pad": "x" * 100_000}))
    script = textwrap.dedent(
        f"""
        import json, sys
        from robotio.atomic import atomic_write_text
        for n in range(100000):
            atomic_write_text({str(path)!r}, json.dumps({{"n": n, "pad": "x" * 100000}}))
            if n == 3:
                print("writing", flush=True)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    proc.kill()
    proc.wait()
    assert json.loads(path.read_text())["n"] >= 3
    leftovers = [p for p in os.listdir(tmp_path) if p != "memory.json"]
    assert all(p.endswith(".tmp") for p in leftovers)  # at most a stray temp file, never a torn target


def test_an_npz_written_from_blocks_reads_back_as_numpy_wrote_it(tmp_path):
    """The memory file's writer: blocks of rows become one array, never built in memory; every
    other entry is as ``np.savez`` writes it (np.load reads the file)."""
    import numpy as np

    rng = np.random.default_rng(0)
    blocks = [rng.normal(size=(n, 5)).astype(np.float16) for n in (3, 0, 4, 1)]
    arrays = {"eyes": np.array('{"format": "x"}'), "lessons": blocks, "labels": np.array(["apple", "lime"]),
              "weights": np.asfortranarray(rng.normal(size=(3, 4))), "ids": np.arange(6)}
    atomic_write_npz(tmp_path / "m.npz", arrays)
    back = read_npz(tmp_path / "m.npz", "a test file")
    np.testing.assert_array_equal(back["lessons"], np.concatenate(blocks))
    assert back["lessons"].dtype == np.float16 and str(back["eyes"]) == '{"format": "x"}'
    for name in ("labels", "weights", "ids"):
        np.testing.assert_array_equal(back[name], arrays[name])
    np.savez(tmp_path / "numpy.npz", **{**arrays, "lessons": np.concatenate(blocks)})
    with np.load(tmp_path / "numpy.npz") as theirs:
        assert sorted(theirs.files) == sorted(back)


def test_blocks_of_another_shape_or_dtype_are_refused_by_name(tmp_path):
    import numpy as np

    with pytest.raises(ValueError, match=r"lessons: block 1 is float32\(2, 4\), not float32 \(n, 5\)"):
        atomic_write_npz(tmp_path / "m.npz", {"lessons": [np.zeros((1, 5), np.float32), np.zeros((2, 4), np.float32)]})
    with pytest.raises(ValueError, match="lessons: block 1 is float16"):
        atomic_write_npz(tmp_path / "m.npz", {"lessons": [np.zeros((1, 5), np.float32), np.zeros((1, 5), np.float16)]})
    with pytest.raises(ValueError, match="no blocks"):
        atomic_write_npz(tmp_path / "m.npz", {"lessons": []})
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary file left
