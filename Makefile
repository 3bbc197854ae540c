# One venv per checkout; every target that runs derive depends on it.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
JOBS   ?= 2

.PHONY: demo test test-all test-hostile generate check-generated bench clean clik-demo firmware-test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

## demo: set up and run derive on the PUMA 560
demo: $(STAMP)
	$(VENV)/bin/derive jacobian robots/puma560.yaml
	$(VENV)/bin/derive generate robots/puma560.yaml --out out
	head -n 40 out/puma560/puma560.h
	$(VENV)/bin/derive singularities robots/puma560.yaml

## test: the default suite (parallel, slow tests excluded)
# A fixed hash seed makes runs reproducible: sympy's term order (and so the cost of some
# factorizations) follows set iteration order. Generated code does not depend on it (tested).
# --dist loadgroup: each test file runs in one worker (tests/conftest.py makes each file a
# group, as --dist loadfile would), so a module's fixtures and caches (a compiled library, a
# derived model) are built once, not once per worker, and the closed-chain files share one
# worker and its derived models. test-all keeps per-test distribution: its slow files hold
# many long tests.
# PYTHONDONTWRITEBYTECODE= : where the environment sets it, every worker and every `python -m
# derive` the tests start would recompile derive and re-rewrite every test module's asserts
# (about 2 CPU-s a worker); the __pycache__ directories are git-ignored.
test: $(STAMP)
	PYTHONDONTWRITEBYTECODE= PYTHONHASHSEED=0 $(PY) -m pytest -n $(JOBS) --dist loadgroup \
	  -m "not slow" -q

## test-all: everything, slow tests included
test-all: $(STAMP)
	PYTHONDONTWRITEBYTECODE= $(PY) -m pytest -n $(JOBS) -q

## test-hostile: every generated/ robot under ASan+UBSan, 1e4 hostile calls per function,
## asserting the status contract (gcc; clang where installed, else skipped with a reason)
test-hostile: $(STAMP)
	$(PY) -m derive.codegen.hostile generated/*/ --calls 10000 --jobs $(JOBS)

## generate: rebuild generated/ from every spec in robots/ (byte-identical when unchanged)
generate: $(STAMP)
	$(VENV)/bin/derive generate robots/*.yaml --out generated

## check-generated: exit non-zero when generated/ is stale
check-generated: $(STAMP)
	ls robots/*.yaml | xargs -P $(JOBS) -n 3 $(VENV)/bin/derive generate --check --out generated

## firmware-test: every generated robot's self-test, float and double, on QEMU's Cortex-M4F
## (mps2-an386, hard float) and Cortex-M3 (mps2-an385); prints .text and stack per function
# Installs the Arm toolchain and QEMU with apt-get if missing; where it cannot, it says what is
# missing and skips (exit 0), unless FIRMWARE_REQUIRED=1.
firmware-test: $(STAMP)
	@bash tests/firmware/toolchain.sh; rc=$$?; \
	if [ $$rc -eq 3 ]; then \
	  echo "firmware-test: SKIPPED: the Arm toolchain or QEMU is missing (above)"; \
	  [ "$${FIRMWARE_REQUIRED:-0}" = 0 ]; \
	elif [ $$rc -ne 0 ]; then exit $$rc; \
	else $(PY) tests/firmware/harness.py --jobs $(JOBS); fi

## bench: derivation and generated-code benchmarks (figures, not pass/fail tests)
bench: $(STAMP)
	$(PY) benchmarks/bench_derivation.py
	$(PY) benchmarks/bench_statics.py
	$(PY) benchmarks/bench_urdf.py
	$(PY) benchmarks/bench_codegen.py
	$(PY) benchmarks/bench_m4f.py
	$(PY) benchmarks/bench_singularities.py
	$(PY) benchmarks/bench_closed.py
	$(PY) benchmarks/bench_dh.py
	$(PY) benchmarks/bench_generate.py
	$(PY) benchmarks/bench_optimiser.py

## clik-demo: seed 004's comparison of CLIK schemes through the emitted C (table + plots)
clik-demo: $(STAMP)
	$(PY) -m derive.cli.clik_demo --plots build/clik-demo

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
