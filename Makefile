# hetform: `make demo` runs the main job, `make test` the whole suite. Both set up first.
# Setup is idempotent: stamps in .venv/ make a second `make setup` finish in seconds, and a
# changed .msg file (or requirements file, or setup.py) redoes only what depends on it.

PYTHON ?= python3
VENV   := $(CURDIR)/.venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip --disable-pip-version-check -q
BUILD  := $(CURDIR)/build
MSGS   := $(wildcard hetform_msgs/msg/*.msg) hetform_msgs/CMakeLists.txt hetform_msgs/package.xml
PYPKGS := hetform_agent hetform_sim hetform_bringup
PYSRCS := $(shell find $(PYPKGS) -name '*.py' -not -path '*/build/*')
PYTEST_ARGS ?=

.PHONY: setup test test-fast lint demo clean distclean tools

setup: $(VENV)/.stamp-bytecode

tools:
	@for t in cmake g++ make; do command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing build tools:$$missing"; apt-get update -qq && apt-get install -y -qq cmake g++ make >/dev/null; \
	  else echo "error: missing build tools:$$missing (install cmake, g++ and make)"; exit 1; fi; \
	fi

$(VENV)/.stamp-deps: requirements/ros-jazzy.txt requirements/python.txt requirements/test.txt requirements/lock.txt
	@$(MAKE) --no-print-directory tools
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@echo "installing pinned ROS 2 Jazzy wheels and Python dependencies into .venv ..."
	$(PIP) install -r requirements/ros-jazzy.txt -r requirements/python.txt -r requirements/test.txt -c requirements/lock.txt
	@touch $@

$(VENV)/.stamp-msgs: $(VENV)/.stamp-deps $(MSGS)
	@echo "building hetform_msgs ..."
	@rm -rf $(BUILD)/hetform_msgs && mkdir -p $(BUILD)
	@export PATH=$(VENV)/bin:$$PATH AMENT_PREFIX_PATH=$(VENV) CMAKE_PREFIX_PATH=$(VENV); \
	cmake -S hetform_msgs -B $(BUILD)/hetform_msgs -DCMAKE_INSTALL_PREFIX=$(VENV) \
	  -DPython3_EXECUTABLE=$(PY) -DBUILD_TESTING=OFF > $(BUILD)/hetform_msgs.log 2>&1 \
	&& cmake --build $(BUILD)/hetform_msgs -j2 >> $(BUILD)/hetform_msgs.log 2>&1 \
	&& cmake --install $(BUILD)/hetform_msgs >> $(BUILD)/hetform_msgs.log 2>&1 \
	|| { tail -30 $(BUILD)/hetform_msgs.log; echo "error: hetform_msgs build failed (log: $(BUILD)/hetform_msgs.log)"; exit 1; }
	@touch $@

$(VENV)/.stamp-packages: $(VENV)/.stamp-msgs $(foreach p,$(PYPKGS),$(p)/setup.py $(p)/package.xml)
	@echo "installing $(PYPKGS) (editable) ..."
	$(PIP) install --no-deps --no-build-isolation $(foreach p,$(PYPKGS),-e ./$(p))
	@# setup.cfg puts executables in lib/<package> (the ament layout that `ros2 run` expects);
	@# link them into .venv/bin so they are on the venv's PATH as well.
	@for p in $(PYPKGS); do for f in $(VENV)/lib/$$p/*; do ln -sf $$f $(VENV)/bin/; done; done
	@test -x $(VENV)/bin/hetform || { echo "error: .venv/bin/hetform was not installed"; exit 1; }
	@touch $@

# An editable install compiles nothing, and with PYTHONDONTWRITEBYTECODE set (common in
# containers) no import writes a .pyc either: every node process would compile all of
# hetform again at its start (about 0.1 s of CPU each, 42 processes for 40 followers).
# So setup compiles once, as pip does for a regular install; a changed file is compiled again.
$(VENV)/.stamp-bytecode: $(VENV)/.stamp-packages $(PYSRCS)
	@$(PY) -m compileall -q $(PYPKGS)
	@touch $@

test: setup lint
	$(PY) -m pytest $(PYTEST_ARGS)

# The unit tests only: no ROS node spun, no process launched, no whole scenario run (the
# `slow` marker, pytest.ini).
test-fast: setup
	$(PY) -m pytest -m "not slow" $(PYTEST_ARGS)

# ruff (pyflakes + pycodestyle) on every Python file, mypy on the pure cores (pyproject.toml).
lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

# The main job: Example 1 of the paper, one process per node, lockstep, recorded into runs/
# with its plots and summary.
demo: setup
	$(VENV)/bin/hetform --version
	$(VENV)/bin/hetform run example1_pentagram --plots

clean:
	rm -rf $(BUILD) runs .pytest_cache

distclean: clean
	rm -rf $(VENV)
