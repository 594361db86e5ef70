# dcsflow: a thin Makefile over cargo. `make demo` and `make test` are the two entry points.
CARGO ?= cargo
DCS   := target/release/dcs
SHARED ?= ../shared/benchmarks
MODELS := $(wildcard models/*.ctrln)
JOBS  ?= 2

.PHONY: all build demo test lint fmt-check clippy unit bench bench-syntcomp deps snapshots \
	rtl rtl-check testbenches abc-check fpga tables route-check verilate cosim \
	bench-cosim bench-c

all: build

deps:
	@scripts/install-deps.sh

## build: the tools (target/release/dcs, hdlgen) and the examples. `--bins --examples` resolves
## features as the tests do (dev-dependencies on), so these are the very binaries `make unit`
## builds: `make test` and CI build them once (a plain `--workspace` build resolved other
## features for serde, syn, rustix, ... and rebuilt half the dependencies: 6.7 cold minutes).
build: deps
	$(CARGO) build --release --workspace --bins --examples

## demo: synthesize and verify every UAV model, then fly the collab3 mission.
demo: build
	@for m in models/uav_*.ctrln; do \
	  echo "=== dcs synth $$m"; $(DCS) synth $$m || exit 1; \
	  echo "=== dcs verify $$m"; $(DCS) verify $$m || exit 1; \
	done
	@mkdir -p out
	@echo "=== dcs sim scenarios/collab3.toml"
	$(DCS) sim scenarios/collab3.toml --plot out/collab3.svg --trace out/collab3.csv --json
	$(DCS) sim scenarios/collab3.toml --plot out/collab3.png

## test: formatting, lints and every test (what CI runs).
test: deps fmt-check clippy unit cosim rtl-check
	$(MAKE) testbenches TB_MAX_BYTES=300000

fmt-check:
	$(CARGO) fmt --all -- --check

## clippy, unit, cosim and route-check build in the release profile (overflow checks on), so CI
## compiles the dependencies once for the tools, the tests and the benchmarks. Clippy lints the
## native cosimulation code too (feature dcs/cosim).
clippy:
	DCS_COSIM_QUICK=1 $(CARGO) clippy --release --workspace --all-targets --features dcs/cosim -- -D warnings

unit:
	DCS_REQUIRE_TOOLS=1 $(CARGO) test --release --workspace

## verilate: Verilate every rtl/ design and every scenario's controllers (comb and seq), compile
## them and their C with the cc crate, and build dcs with them in (`dcs sim --controller
## c|verilator`, `--lockstep`, `--vcd`). Objects are cached in target/cosim-cache by design.
verilate: deps
	$(CARGO) build --release -p dcs --features cosim

## cosim: the native harness's lockstep and mutation tests, and the CLI tests with it built in
## (`make clippy` lints it). DCS_COSIM_QUICK=1: designs above 8,000 muxes compile at -O0 here
## (correct, not fast; `make verilate` and `make bench-cosim` build them optimized).
## `--workspace` keeps the dependencies' features those of `make unit`, so nothing recompiles
## (with `-p dcs-cosim` cargo resolves features for that package alone and rebuilt them all).
cosim: deps
	DCS_COSIM_QUICK=1 DCS_REQUIRE_TOOLS=1 $(CARGO) test --release --workspace --features dcs/cosim \
	  --test lockstep --test cosim_cli

## bench-cosim: per-tick latency of every controller implementation, then the generated C
## called directly (bench_c.py, on the same controllers: `--extraction auto`, and the size
## sweep's models written by the sweep_models example), written into README.md's "Cosimulation" latency block
## (BENCH_README=out/x.md writes a copy instead). BENCH_PIN: a prefix for the measuring
## processes, e.g. `chrt -f 50 taskset -c 1` on a loaded machine (as root). The tick and
## closed-loop results of earlier runs are removed first (designs that no longer exist).
BENCH_README ?= README.md
BENCH_PIN ?=
bench-cosim: build
	DCS_COSIM_SWEEP=1 $(CARGO) bench -p dcs-cosim --features native --no-run
	@mkdir -p out
	rm -rf target/criterion/tick target/criterion/closed_loop
	uptime > out/bench-cosim.load
	DCS_COSIM_SWEEP=1 $(BENCH_PIN) $(CARGO) bench -p dcs-cosim --features native
	@mkdir -p out/bench-c-models
	for s in delivery5 collab3 vrp10; do \
	  $(DCS) model scenarios/$$s.toml -o out/bench-c-models/$${s}_mission.ctrln || exit 1; done
	$(DCS) model --axis scenarios/delivery5.toml -o out/bench-c-models/axis.ctrln
	target/release/examples/sweep_models out/bench-c-models
	$(BENCH_PIN) python3 scripts/bench_c.py --extraction auto --json out/bench-c.json \
	  $(patsubst rtl/%/,models/%.ctrln,$(wildcard rtl/*/)) out/bench-c-models/*.ctrln
	uptime >> out/bench-cosim.load
	@[ "$(BENCH_README)" = README.md ] || cp README.md $(BENCH_README)
	python3 scripts/cosim_table.py --criterion target/criterion --c out/bench-c.json \
	  --load out/bench-cosim.load --readme $(BENCH_README)

## bench-c: per-tick latency of the generated C (hdlgen --c-lowering composed, table, walk, muxes; gcc -O3;
## README "Cosimulation").
bench-c: build
	python3 scripts/bench_c.py

## snapshots: regenerate the error-message snapshots after a deliberate change.
snapshots:
	UPDATE_SNAPSHOTS=1 $(CARGO) test --release --workspace snapshot

## bench: criterion benchmarks (timings live here and in the README, never in tests).
bench: bench-cosim bench-c
	$(CARGO) bench --workspace --exclude dcs-cosim

## bench-syntcomp: every shared SYNTCOMP game, verdict checked against INDEX.tsv.
## SYNTCOMP_TIMEOUT: seconds per game and engine (the README table uses 20; CI uses 10 and
## --no-ands, since abc-check counts the AND gates).
SYNTCOMP_TIMEOUT ?= 20
SYNTCOMP_ARGS ?=
bench-syntcomp: build
	python3 scripts/bench_syntcomp.py --dir $(SHARED)/syntcomp --jobs $(JOBS) --timeout $(SYNTCOMP_TIMEOUT) $(SYNTCOMP_ARGS) --out out/bench-syntcomp.md

## rtl: regenerate rtl/ and testbenches/ (Verilog, VHDL, C; comb and seq) for every model.
HDLGEN := target/release/hdlgen
rtl: build
	scripts/gen-rtl.sh $(HDLGEN) rtl testbenches

## rtl-check: fail when the checked-in rtl/ or testbenches/ differ from a fresh generation.
rtl-check: build
	scripts/gen-rtl.sh $(HDLGEN) out/rtl-check/rtl out/rtl-check/testbenches
	diff -r rtl out/rtl-check/rtl && diff -r -x cosim testbenches out/rtl-check/testbenches

## testbenches: run every testbench of rtl/ (iverilog, verilator, ghdl, gcc).
## TB_MAX_BYTES: designs whose Verilog is larger are skipped (empty: no limit); `make test`
## passes 300 kB: the two flight controllers (8,000- and 16,000-mux, 0.6-1.4 MB of Verilog)
## take 6 minutes (uav_altitude alone, loaded machine) and more there; equiv_all still proves their Verilog and VHDL formally equal and replays 10^6 C
## vectors, and the cosim lockstep runs their Verilated RTL (no iverilog/GHDL simulation of
## them in `make test`).
TB_MAX_BYTES ?=
testbenches: build
	TB_MAX_BYTES=$(TB_MAX_BYTES) scripts/run-testbenches.sh rtl testbenches

## abc-check: model-check the AIGER output of every realizable shared SYNTCOMP game with ABC.
abc-check: build
	scripts/abc-check.sh $(HDLGEN) $(SHARED)/syntcomp out/abc-check

## fpga: yosys synth_ice40 + nextpnr-ice40 (HX8K) of every rtl/ Verilog design, then of every
## model's Verilog generated with --controller-care reachable (out/fpga-reach/rtl).
fpga: build
	scripts/fpga.sh rtl out/fpga
	rm -rf out/fpga-reach/rtl
	for m in models/*.ctrln; do n=$$(basename $$m .ctrln); for s in comb seq; do \
	  $(HDLGEN) --target verilog --style $$s --controller-care reachable $$m \
	    -o out/fpga-reach/rtl/$$n/verilog >/dev/null || exit 1; done; done
	@printf '\nThe same models with --controller-care reachable:\n\n'
	scripts/fpga.sh out/fpga-reach/rtl out/fpga-reach

## tables: the routing tables of the paper's Section 5 (make tables writes them into README.md;
## CI writes them into out/README.tables.md with TABLES_README=out/README.tables.md).
TABLES_README ?= README.md
## TABLES_DCS_TIMEOUT: seconds per symbolic routing run in `make tables` (the README's tables use 30).
TABLES_DCS_TIMEOUT ?= 30
tables: build
	@[ "$(TABLES_README)" = README.md ] || cp README.md $(TABLES_README)
	target/release/examples/route_tables --readme $(TABLES_README) --root . --shared $(SHARED) --dcs-timeout $(TABLES_DCS_TIMEOUT)

## route-check: exact optima of the symbolic routing method on the shared E-n13-k4 and
## P-n16-k8 (about 7 and 36 s of CPU with bound pruning; the test binary runs two at a time;
## burma14, gr17 and gr24 run in `make test`, skipped without ../shared).
## (`--workspace`, not `-p dcs-sim`: the features, hence the build, stay those of `make unit`.)
route-check:
	$(CARGO) test --release --workspace --lib -- --ignored route::dcs::tests::e_n13_k4_optimum route::dcs::tests::p_n16_k8_optimum

