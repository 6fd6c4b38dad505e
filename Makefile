# Set-up and entry points. Every target installs what it needs into .venv first,
# so on a fresh machine with Python >= 3.11 `make study` and `make test` are all there is to do.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: study test bench clean-venv

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test,report]"
	touch $@

# The default study (see README): for now a demonstration of SRM vs CRM on the ballistic flight.
study: $(VENV)/.installed
	$(BIN)/crmsim simulate --trajectory ballistic --scheme srm --omega-r1 60 --imu paper_table1
	$(BIN)/crmsim simulate --trajectory ballistic --scheme crm --omega-r1 60 --k 2 --imu paper_table1

test: $(VENV)/.installed
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed
	$(BIN)/python benchmarks/bench_single.py

clean-venv:
	rm -rf $(VENV)
