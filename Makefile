# Set-up and entry points. Every target installs what it needs into .venv first,
# so on a fresh machine with Python >= 3.11 `make study` and `make test` are all there is to do.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: study demo test bench clean-venv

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
	$(BIN)/snakemake --cores 2

# A quick look: SRM vs CRM on the ballistic flight, one run each.
demo: $(VENV)/.installed-study
	$(BIN)/crmsim simulate --trajectory ballistic --scheme srm --omega-r1 60 --imu paper_table1
	$(BIN)/crmsim simulate --trajectory ballistic --scheme crm --omega-r1 60 --k 2 --imu paper_table1

test: $(VENV)/.installed
	$(BIN)/python -m pytest -q -n 2 --dist worksteal

bench: $(VENV)/.installed
	$(BIN)/python benchmarks/bench_single.py
	$(BIN)/python benchmarks/bench_batch.py

clean-venv:
	rm -rf $(VENV)
