# Set-up and entry points. Every target installs what it needs into .venv first,
# so on a fresh machine with Python >= 3.11 `make study` and `make test` are all there is to do.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: study demo test bench clean-venv

# The package's own modules byte-compiled in place before every entry point: an editable install leaves
# them as sources, and where PYTHONDONTWRITEBYTECODE is set (as in many containers) every workflow job
# and test process would compile them again, about a tenth of a second each (docs/performance.md).
# Modules already compiled and unchanged are skipped; Python ignores a .pyc whose source has changed.
BYTECODE = $(BIN)/python -m compileall -q src

# A study needs the package and the PDF report; the tests also need the test tools (the [test] extra).
$(VENV)/.installed-study: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[report]"
	touch $@

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test,report]"
	touch $@

# The default study (config/config.yaml) end to end: results/ and reports/ (profiles/default: 2 cores).
study: $(VENV)/.installed-study
	$(BYTECODE)
	$(BIN)/snakemake --cores 2

# A quick look: SRM vs CRM on the ballistic flight, one run each.
demo: $(VENV)/.installed-study
	$(BYTECODE)
	$(BIN)/crmsim simulate --trajectory ballistic --scheme srm --omega-r1 60 --imu paper_table1
	$(BIN)/crmsim simulate --trajectory ballistic --scheme crm --omega-r1 60 --k 2 --imu paper_table1

test: $(VENV)/.installed
	$(BYTECODE)
	$(BIN)/python -m pytest -q -n 2 --dist worksteal

bench: $(VENV)/.installed
	$(BYTECODE)
	$(BIN)/python benchmarks/bench_single.py
	$(BIN)/python benchmarks/bench_batch.py

clean-venv:
	rm -rf $(VENV)
