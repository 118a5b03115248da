# taga-mj: the two commands a new user runs are `make walk` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: walk test test-slow lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	@# setuptools boxes a warning about editable installs in every build; it is advice
	@# about a layout this repository does not have (no stray taga_mj folder elsewhere)
	PYTHONWARNINGS="ignore:Editable installation" $(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job: walk 60 s, write the report (figures, human comparison, the
# paper's claims) and the video. Without an OpenGL back end the video step says
# which system package to install (exit status 1) and the rest still stands.
walk: $(STAMP)
	$(VENV)/bin/taga-mj walk --duration 60 --out renders/walk
	$(VENV)/bin/taga-mj report --run renders/walk
	$(VENV)/bin/taga-mj render --run renders/walk --out renders/walk.mp4 || [ $$? -eq 1 ]

test: $(STAMP)
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check taga_mj tests scripts

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow

bench: $(STAMP)
	$(VENV)/bin/taga-mj bench --out renders/bench.json

clean:
	rm -rf $(VENV) build *.egg-info
