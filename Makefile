# quadmpc top-level tasks. PYTHON is the interpreter of the environment quadmpc is installed in.
PYTHON ?= python3
OUT ?= out
PATH_KIND ?= circle

.PHONY: help install codegen check-codegen test sim demo bench clean

help:
	@echo "make install        pip install -e '.[test]' (builds the cffi extension from generated/)"
	@echo "make codegen        regenerate generated/ from codegen/ (CasADi model + C templates)"
	@echo "make check-codegen  fail if generated/ differs from what the generator writes"
	@echo "make sim           fly the simulated quadrotor on the report's circle ($(OUT)/)"
	@echo "make demo           solve one axis with both instances and plot the plan ($(OUT)/)"
	@echo "make test           run the whole test suite"
	@echo "make bench          solver benchmark (bench-out/)"

install:
	$(PYTHON) -m pip install -e '.[test]'

codegen:
	$(PYTHON) -m codegen --out generated

check-codegen:
	$(PYTHON) -m codegen --out generated --check

sim:
	quadmpc sim --path $(PATH_KIND) --out $(OUT)

demo:
	$(PYTHON) -m quadmpc.demo --out $(OUT)

test: check-codegen
	$(PYTHON) -m pytest tests

bench:
	$(PYTHON) -m quadmpc.bench --out bench-out

clean:
	rm -rf build *.egg-info quadmpc/_native*.so quadmpc/_native.c $(OUT) bench-out
