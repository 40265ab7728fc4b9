# Two commands set everything up: `make up` runs the system, `make test` runs the tests.
# Both create .venv when it is missing or older than pyproject.toml.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
RUN    := .run
SYSTEM ?= deploy/system.toml
DATA   ?= data
SETS   ?=
ARGS   ?=
DETACH ?=

.PHONY: install up down status test lint bench data samples models clean release-examples

install: $(STAMP)

# Open3D's wheel links libusb-1.0 but does not ship it.
$(VENV)/.system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
	  echo "installing libusb-1.0-0 (needed by Open3D)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libusb-1.0-0 >/dev/null; \
	fi
	@mkdir -p $(VENV) && touch $@

$(STAMP): pyproject.toml $(VENV)/.system-deps
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	@# OpenCV's main and contrib wheels both install cv2: an environment made with the main
	@# one (before the Haar cascades were needed) drops both, so the contrib one installs whole
	@if $(PY) -m pip show -q opencv-python-headless 2>/dev/null; then \
	  $(PY) -m pip uninstall -q -y opencv-python-headless opencv-contrib-python-headless; fi
	$(PY) -m pip install -q -e '.[dev]'
	@# compile the Numba kernels into their caches now, not in a service's first start
	$(PY) -c 'import services.fusion.kernels as f, services.perception.kernel as p; f.warm_up(); p.warm_up()'
	@touch $@

up: $(STAMP)
ifeq ($(DETACH),)
	$(PY) -m services.supervisor --system $(SYSTEM) $(ARGS)
else
	@mkdir -p $(RUN)
	@nohup $(PY) -m services.supervisor --system $(SYSTEM) --pid-file $(RUN)/supervisor.pid $(ARGS) \
	  > $(RUN)/supervisor.log 2>&1 &
	@$(VENV)/bin/hri status --wait 30 >/dev/null \
	  && echo "system up (log: $(RUN)/supervisor.log; stop with 'make down')" \
	  || { echo "supervisor did not come up; see $(RUN)/supervisor.log"; exit 1; }
endif

down:
	@if [ -f $(RUN)/supervisor.pid ]; then \
	  pid=$$(cat $(RUN)/supervisor.pid); kill -TERM $$pid 2>/dev/null || true; \
	  while kill -0 $$pid 2>/dev/null; do sleep 0.1; done; echo "system down"; \
	else echo "no detached system running ($(RUN)/supervisor.pid not found)"; fi

status: $(STAMP)
	@$(VENV)/bin/hri status

lint: $(STAMP)
	$(VENV)/bin/ruff check common services tests bench
	$(VENV)/bin/ruff format --check common services tests bench
	$(VENV)/bin/mypy

# Two passes: everything but the live simulated world on two workers, then the tests that run
# the world (tests.conftest.WORLD) one at a time with the machine to themselves, so that a busy
# neighbour does not starve their services of the CPU; 5 is pytest's "no test selected".
test: $(STAMP) lint
	$(PY) -m pytest -n 2 -m 'not slow and not world' --cov --cov-branch --cov-report= $(ARGS) \
	  || [ $$? -eq 5 ]
	$(PY) -m pytest -m 'world and not slow' --cov --cov-append --cov-branch \
	  --cov-report=term:skip-covered $(ARGS) || [ $$? -eq 5 ]

bench: $(STAMP)
	$(MAKE) data SETS=activity
	$(PY) -m pytest -m slow $(ARGS) || [ $$? -eq 5 ]  # 5: no slow test yet
	$(PY) -m bench > bench/RESULTS.new && mv bench/RESULTS.new bench/RESULTS.md && cat bench/RESULTS.md

# The data sets of the evaluations, rendered from seeds (a few GB; outside git).
# `make data SETS=activity,tracking` builds only those; a sequence already built is kept.
data: $(STAMP)
	$(PY) -m services.sensors.datasets --out $(DATA) $(if $(SETS),--sets $(SETS))

# The activity recogniser the service loads (committed: 155 kB), trained from the
# activity set; the same data give the same file.
models: $(STAMP)
	$(MAKE) data SETS=activity
	$(VENV)/bin/hri activity train --data $(DATA)/activity --out deploy/models/activity.npz

# The small recordings committed in recordings/ (the tests play them).
samples: $(STAMP)
	$(PY) -m services.sensors.datasets --samples recordings

clean:
	rm -rf $(VENV) $(RUN) .coverage .coverage.* htmlcov .mypy_cache .ruff_cache

# Freeze the valid examples of the current schema versions (new ones only; an edited
# released example is refused: a breaking change needs a new namespace version).
release-examples: $(STAMP)
	$(PY) -m tests.contract.release
