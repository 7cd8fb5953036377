# quadmpc top-level tasks. PYTHON is the interpreter of the environment quadmpc is installed in.
PYTHON ?= python3
OUT ?= out
PATH_KIND ?= circle

.PHONY: help install codegen check-codegen test sim experiments demo bench worst-case fuzz firmware sil loop icount clean

help:
	@echo "make install        pip install -e '.[test]' (builds the cffi extension from generated/)"
	@echo "make codegen        regenerate generated/ (the packaged drop) from codegen/, csrc/ (CasADi: new maps only)"
	@echo "make check-codegen  fail if generated/ differs from what the generator writes"
	@echo "make sim            fly the simulated quadrotor on the report's circle ($(OUT)/)"
	@echo "make experiments    the report's experiments, both costs + moving target ($(OUT)/experiments)"
	@echo "make demo           solve one axis with both costs and plot the plan ($(OUT)/)"
	@echo "make test           run the whole test suite (JOBS=auto xdist workers; JOBS=0 serial)"
	@echo "make bench          solver benchmark vs DAQP, scaling N=5..40, targets (bench-out/; BENCH_ARGS=--quick)"
	@echo "make worst-case     dense search of the solver's worst-case iteration count"
	@echo "make fuzz           libFuzzer on the axis and flight entry points (600 s each)"
	@echo "make firmware       Cortex-M4F libqmpc.a (-Werror) + nm/size/stack reports"
	@echo "make sil            replay recorded inputs under QEMU mps2-an386, compare bit-exactly"
	@echo "make icount         Cortex-M4F instructions per axis solve and per flight step"
	@echo "make loop           C-only host firmware loop flying the simulated quadrotor, vs the Python loop"

install:
	$(PYTHON) -m pip install -e '.[test]'

# `python -m codegen` runs from the checkout (the installed name is quadmpc_codegen)
codegen:
	$(PYTHON) -m codegen --out generated

check-codegen:
	$(PYTHON) -m codegen --out generated --check

sim:
	quadmpc sim --path $(PATH_KIND) --out $(OUT)

experiments:
	quadmpc experiments --out $(OUT)/experiments

demo:
	$(PYTHON) -m quadmpc_tools.demo --out $(OUT)

# JOBS: pytest-xdist workers. auto = one per physical core (2 on the project's machines, more
# on a bigger one; physical, not logical, because many tests run compilers and make -j of their
# own); JOBS=N sets the count, JOBS=0 runs the suite serially in this process.
JOBS ?= auto
test: check-codegen
	$(PYTHON) -m pytest tests -n $(JOBS) --durations=20

# BENCH_ARGS: e.g. --quick (docs/benchmark.md)
bench:
	$(PYTHON) -m quadmpc_tools.bench --out bench-out $(BENCH_ARGS)

# Dense search for the worst-case iteration count (docs/worst-case.md)
worst-case:
	mkdir -p build
	$(CC) -O2 -std=c99 -ffp-contract=off -Igenerated/include -Igenerated/src generated/src/*.c \
	    firmware/bench/worst_case.c -lm -o build/worst_case
	for seed in 1 2 3; do build/worst_case 1000000 $$seed; done

# libFuzzer + ASan/UBSan on the C entry points, FUZZ_SECONDS per target (tests/fuzz/)
FUZZ_SECONDS ?= 600
fuzz:
	bash tests/fuzz/run_fuzz.sh $(FUZZ_SECONDS)

# PYTHON must be on PATH or absolute: the sub-make runs in firmware/.
firmware sil loop icount:
	$(MAKE) -C firmware $@ PYTHON="$(PYTHON)"

clean:
	rm -rf build *.egg-info quadmpc/_native*.so quadmpc/_native.c $(OUT) bench-out
