# Quick start: `make run` and `make test`. Both create .venv when it is missing or when
# pyproject.toml changed since the last install, and are no-ops for set-up otherwise.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
EXTRAS := test,sim,mujoco,plot,bench,viz,camera,ur,cluster

.PHONY: run test venv clean

$(STAMP): pyproject.toml examples/third_party_plugin/pyproject.toml Makefile
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[$(EXTRAS)]"
	$(BIN)/python -m pip install -q --no-deps -e examples/third_party_plugin
	@touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(BIN)/tacframe run examples/sim-air.yaml --set world.object=glue_bottle \
		--set world.picture_path=out/sim-air.png --record out/sim-air.mcap
	$(BIN)/tacframe plot out/sim-air.mcap -o out/sim-air-plot.png
	@echo "final state: out/sim-air.png; the episode: out/sim-air-plot.png; the data: out/sim-air.mcap"

test: $(STAMP)
	$(BIN)/python -m pytest -x -q -n auto

clean:
	rm -rf $(VENV) out .pytest_cache
