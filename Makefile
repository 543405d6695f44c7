# All set-up happens here: a fresh machine needs only Python 3.11, make and network access to PyPI.
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= out

.PHONY: demo test lint clean

$(VENV)/.installed: setup.cfg pyproject.toml requirements.lock
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch first: its CPU build lies on this machine's disk; asked for later it would pull CUDA.
	$(PY) -m pip install -q torch==2.13.0
	# the locked versions: MuJoCo reproduces a simulation bit for bit only within one version
	$(PY) -m pip install -q -c requirements.lock -e '.[dev,distributed]'
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/guidewalk demo --out $(OUT)

test: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -n 2 -q

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf $(VENV) $(OUT) *.egg-info .pytest_cache .ruff_cache .hypothesis
