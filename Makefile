PYTHON ?= python3
VENV := .venv
# built third-party artefacts (the DAIDALUS jar) stay inside the repository
export PNCAG_CACHE_DIR := $(CURDIR)/.cache
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast docs cli-reference venv clean daidalus

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,docs,bluesky,orca,dask,daidalus,envs,learn]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/pncag reproduce --out out/

# the DAIDALUS jar, built from ../shared/vendor/daidalus or $$PNCAG_DAIDALUS into .cache/ (once per source)
daidalus: $(STAMP)
	$(BIN)/python -m pncag.daidalus

# the whole suite (CI) on both cores, a long test taken by whichever core is free (worksteal), then the documentation site with --strict
test: $(STAMP) daidalus
	$(BIN)/python -m pytest -q -n 2 --dist worksteal --durations=25
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet --site-dir site

# the edit loop: everything that neither compiles the engine nor runs the comparisons or BlueSky, on both cores
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist worksteal -m "not engine and not slow"

docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

cli-reference: $(STAMP)
	$(BIN)/python -c "from pncag.cli import reference_markdown; print(reference_markdown(), end='')" > docs/cli-reference.md

clean:
	rm -rf $(VENV) out site .pytest_cache .hypothesis
