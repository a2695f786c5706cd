# Two commands do all the set-up on a fresh machine (see README):
#   make main   - the main job (experiments, training, the node graph, a bag in bags/)
#   make test   - the test suite (what .ci/run calls)
# Both create or reuse the virtual environment in $(VENV).
VENV ?= .venv
PYTHON ?= python3
STAMP := $(VENV)/.installed

.PHONY: main test bench lint clean

$(STAMP): requirements/ros-wheels.txt requirements/base.txt requirements/test.txt \
		requirements/bench.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q -r requirements/ros-wheels.txt -r requirements/base.txt \
		-r requirements/test.txt -r requirements/bench.txt
	$(VENV)/bin/pip install -q --no-deps -e .
	$(VENV)/bin/python -c 'from pulltoy_ros.msgs.cdr_kernels import compile_all_kernels; compile_all_kernels()'
	touch $(STAMP)

main: $(STAMP)
	$(VENV)/bin/pulltoy main --out out/main

test: $(STAMP)
	$(VENV)/bin/python -m pytest

bench: $(STAMP)
	$(VENV)/bin/python -m bench.run_all

clean:
	rm -rf $(VENV) build install log out
