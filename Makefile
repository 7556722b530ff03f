# The two commands of the README: `make run` and `make test`.
# Both create the virtual environment on first use and reinstall only when
# pyproject.toml changes (the stamp file records the last successful install).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: run test install lint bench clean

run: $(STAMP)
	$(PY) chat.py

# The suite's files are spread over one worker per core (pytest-xdist; a file's tests stay
# together, so a module's fixtures are built once); -n0 runs it in one process.
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadfile

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --upgrade pip
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[server,asr,ray,dev]'
	touch $(STAMP)

lint: $(STAMP)
	$(PY) -m ruff check .

bench: $(STAMP)
	for b in benchmarks/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info
