# swarm_nav: the two commands a newcomer needs are `make demo` and `make test`.
# `make setup` builds everything into .venv (nothing outside the repository); it is idempotent
# and does nothing when nothing changed.

PYTHON ?= python3
VENV   ?= .venv
BUILD  ?= build

PY      := $(VENV)/bin/python
PYVER   := $(shell $(PYTHON) -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)
LOGS    := $(BUILD)/logs
MSG_SRC := $(wildcard msg_defs/msg/*.msg) msg_defs/CMakeLists.txt msg_defs/package.xml

# A failing step names itself and its log.
fail = { echo "make setup: step '$(1)' failed$(if $(2), (log: $(2)),)" >&2; $(if $(2),tail -n 30 $(2) >&2;) exit 1; }

.PHONY: setup example-plugin test test-unit demo bench lint mutants clean distclean help
.DEFAULT_GOAL := help

help:
	@echo "make demo   - run the default experiment (one 6-robot trial, recorded) and plot it"
	@echo "make setup  - build .venv: ROS 2 Jazzy wheels, swarm_nav_msgs, swarm_nav and the example plugin (editable)"
	@echo "make test   - lint and run the whole test suite (does the setup when needed)"
	@echo "make lint   - ruff only"
	@echo "make mutants - inject the bugs of tests/mutants/mutants.yaml one at a time (slow)"
	@echo "make clean  - remove build products (keeps .venv)"

setup: $(VENV)/.stamp-swarm_nav $(VENV)/.stamp-example-plugin

# The example algorithm plugin (docs/plugins.md), installed as a user installs theirs, so that
# the one test command runs its tests (setup.cfg testpaths) and a config can name it.
example-plugin: $(VENV)/.stamp-example-plugin

$(VENV)/.python-$(PYVER):
	@case "$(PYVER)" in 3.10|3.11|3.12|3.13) ;; \
	  "") echo "make setup: step 'python' failed: '$(PYTHON)' does not run (not on PATH?)" >&2; exit 1;; \
	  *) echo "make setup: step 'python' failed: '$(PYTHON)' is Python $(PYVER); need 3.10 to 3.13 (make setup PYTHON=python3.12)" >&2; exit 1;; esac
	@echo "[setup] virtualenv $(VENV) with Python $(PYVER)"
	@rm -rf $(VENV)
	@$(PYTHON) -m venv $(VENV) || $(call fail,virtualenv)
	@$(PY) -m pip install --quiet --upgrade pip || $(call fail,pip upgrade)
	@touch $@

$(VENV)/.stamp-deps: $(VENV)/.python-$(PYVER) .ci/requirements.txt
	@echo "[setup] Python dependencies (.ci/requirements.txt)"
	@mkdir -p $(LOGS)
	@$(PY) -m pip install --quiet -r .ci/requirements.txt > $(LOGS)/pip.log 2>&1 || $(call fail,python dependencies,$(LOGS)/pip.log)
	@touch $@

# swarm_nav_msgs is a regular ament_cmake/rosidl package; installing it with the virtualenv as
# prefix puts the Python module in site-packages and the typesupport libraries in .venv/lib,
# where the wheels' bootstrapper already points LD_LIBRARY_PATH: nothing needs sourcing.
$(VENV)/.stamp-msgs: $(VENV)/.stamp-deps $(MSG_SRC)
	@echo "[setup] swarm_nav_msgs (cmake + rosidl)"
	@mkdir -p $(LOGS)
	@export PREFIX="$$(cd $(VENV) && pwd)"; \
	 export PATH="$$PREFIX/bin:$$PATH" CMAKE_PREFIX_PATH="$$PREFIX" AMENT_PREFIX_PATH="$$PREFIX"; \
	 { cmake -S msg_defs -B $(BUILD)/msg_defs -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
	     -DCMAKE_INSTALL_PREFIX="$$PREFIX" -DPython3_EXECUTABLE="$$PREFIX/bin/python" \
	     > $(LOGS)/msgs-configure.log 2>&1 || $(call fail,swarm_nav_msgs configure,$(LOGS)/msgs-configure.log); } && \
	 { cmake --build $(BUILD)/msg_defs -j2 > $(LOGS)/msgs-build.log 2>&1 || $(call fail,swarm_nav_msgs build,$(LOGS)/msgs-build.log); } && \
	 { cmake --install $(BUILD)/msg_defs > $(LOGS)/msgs-install.log 2>&1 || $(call fail,swarm_nav_msgs install,$(LOGS)/msgs-install.log); }
	@cd / && $(CURDIR)/$(PY) -c "import swarm_nav_msgs.msg" || $(call fail,swarm_nav_msgs import check)
	@touch $@

$(VENV)/.stamp-swarm_nav: $(VENV)/.stamp-msgs setup.py setup.cfg package.xml
	@echo "[setup] swarm_nav (editable)"
	@$(PY) -m pip install --quiet --no-deps --no-build-isolation -e . > $(LOGS)/swarm_nav.log 2>&1 || $(call fail,swarm_nav editable install,$(LOGS)/swarm_nav.log)
	@cd / && $(CURDIR)/$(PY) -c "import rclpy, swarm_nav_msgs.msg, swarm_nav" || $(call fail,import check)
	@touch $@
	@echo "[setup] done: . $(VENV)/bin/activate"

PLUGIN := examples/swarm_nav_example_plugin
$(VENV)/.stamp-example-plugin: $(VENV)/.stamp-swarm_nav $(PLUGIN)/setup.py $(PLUGIN)/package.xml
	@echo "[setup] swarm_nav_example_plugin (editable)"
	@$(PY) -m pip install --quiet --no-deps --no-build-isolation -e $(PLUGIN) > $(LOGS)/example-plugin.log 2>&1 || $(call fail,example plugin editable install,$(LOGS)/example-plugin.log)
	@cd / && $(CURDIR)/$(PY) -c "from swarm_nav.controllers import registry; registry.get('gradient_follower')" || $(call fail,example plugin import check)
	@touch $@

# The main job: the embedded default experiment (config/default.yaml).
demo: setup
	$(PY) run_experiment.py

# The one test command (README, .ci/run): ruff runs inside the suite (tests/unit/test_lint.py).
# Two test processes (pytest-xdist), each taking whole files (--dist loadfile: a module's
# fixtures are built once, in one process); the 15 slowest tests are listed at the end.
TEST_WORKERS ?= 2
test: setup
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile --durations=15

test-unit: setup
	$(PY) -m pytest tests/unit

lint: setup
	$(PY) -m ruff check .

# Not part of `make test`: each mutant re-runs the tests that must catch it (about 15 minutes).
mutants: setup
	$(PY) tests/mutants/run.py

clean:
	rm -rf $(BUILD) .pytest_cache .ruff_cache
	find . -name __pycache__ -not -path './$(VENV)/*' -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) *.egg-info

# Benchmarks print numbers and write bench/results.json; they are not tests.
bench: setup
	$(PY) bench/run_bench.py
