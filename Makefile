# glaudit: one command regenerates every table and figure, one runs the tests.
#   make reproduce   # venv from requirements.lock, fetch + verify AGC data, paper profile
#   make test        # venv from requirements.lock, then pytest
# AGC data: downloaded into the cache from the official records, or read from a local mirror:
#   make reproduce GLAUDIT_AGC_MIRROR=../shared/data/agc
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.glaudit-installed
PYTEST_ARGS ?=

.PHONY: venv reproduce smoke tutorial test check check-reproduce report clean-build
venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	touch $@

reproduce: venv
	$(BIN)/glaudit fetch
	$(BIN)/glaudit reproduce --profile paper

smoke: venv
	$(BIN)/glaudit reproduce --profile smoke

# the tutorial, executed with its answers filled in (about 20 s), into build/smoke/notebooks/
tutorial: venv
	$(BIN)/glaudit reproduce --profile smoke --only tutorial_reward_audit

check: venv
	$(BIN)/glaudit data check

# re-execute the notebooks that train nothing (paper profile) into a scratch folder and fail,
# naming the table and first differing cell, when a committed table differs
CHECK_NOTEBOOKS ?= 00_data 01_components 05_comparability 06_calibration 08_agc_scoring
check-reproduce: venv
	$(BIN)/glaudit reproduce --check --profile paper --only $(CHECK_NOTEBOOKS)

# pytest's exit code 5 ("no tests ran") is turned into a failure with a message.
test: venv
	@$(BIN)/python -m pytest $(PYTEST_ARGS); rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; exit $$rc

# the static site of the paper profile's executed notebooks (docs/; after make reproduce)
report: venv
	$(BIN)/glaudit report --profile paper

clean-build:
	rm -rf build
