# hdrfilm -- a thin wrapper over CMake (as OpenImageIO's Makefile is).
#
#   make            build (into build/)
#   make demo       install missing packages, build, run the pipeline on data/
#   make test       install missing packages, build, run every test
#   make bench      speed and error, against oiiotool where installed
#   make test-sanitize  every test again under ASan + UBSan (in build-sanitize/)
#   make fuzz       each libFuzzer target of tests/fuzz for FUZZ_SECONDS (in build-fuzz/)
#   make install PREFIX=/opt/hdrfilm

BUILD  ?= build
PREFIX ?= /usr/local
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)
BIN     = $(BUILD)/bin
GENERATOR = $(shell command -v ninja >/dev/null 2>&1 && echo Ninja || echo "Unix Makefiles")

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c

.PHONY: all build deps demo test test-sanitize fuzz bench install clean

all: build

deps:
	@scripts/install-deps

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Release \
	      -DCMAKE_INSTALL_PREFIX=$(PREFIX)

build: $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

demo: deps
	@$(MAKE) --no-print-directory build
	@mkdir -p out
	$(BIN)/hdrfilter data/courtyard.exr --filter mitchell --resolution 960x480 \
	    | $(BIN)/hdrbloom --radius 0.2 --weight 0.1 \
	    | $(BIN)/hdrtonemap --op reinhard02 \
	    | $(BIN)/hdrgamma --display sRGB | $(BIN)/hdrdither --bits 8 -o out/demo.png
	@echo "demo: wrote out/demo.png"

test: deps
	@$(MAKE) --no-print-directory build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# The whole ctest suite under AddressSanitizer + UndefinedBehaviorSanitizer,
# in its own build folder.  Any finding stops the program (halt_on_error, and
# -fno-sanitize-recover in cmake/Sanitize.cmake) with exit code 86, which no
# tool uses, so a CLI test expecting exit 1 or 2 fails too.  Leaks are
# reported; tests/sanitize/*.supp may only name Debian's libraries.
SAN_BUILD ?= build-sanitize
SANITIZE  ?= address,undefined
SAN_SUPP   = $(CURDIR)/tests/sanitize
# alloc_dealloc_mismatch=0: OIIO 2.4.7's OpenEXR core reader (Debian's
# libOpenImageIO, OpenEXRCoreInput::read_native_scanlines) frees with delete
# what it allocated with new[]; GCC 12's ASan cannot suppress that check for
# one library, so it is off (every other check stays on).
export_san = ASAN_OPTIONS=halt_on_error=1:exitcode=86:detect_leaks=1:strict_init_order=1:detect_stack_use_after_return=1:alloc_dealloc_mismatch=0 \
	LSAN_OPTIONS=suppressions=$(SAN_SUPP)/lsan.supp:print_suppressions=0:exitcode=86 \
	UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:exitcode=86:suppressions=$(SAN_SUPP)/ubsan.supp

test-sanitize: deps
	cmake -S . -B $(SAN_BUILD) -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	      -DHDRFILM_SANITIZE=$(SANITIZE)
	$(export_san) cmake --build $(SAN_BUILD) -j $(JOBS)
	$(export_san) ctest --test-dir $(SAN_BUILD) --output-on-failure -j $(JOBS)

# libFuzzer (Debian's clang and libfuzzer-14-dev) with ASan + UBSan, every
# target for FUZZ_SECONDS, FUZZ_PARALLEL at a time (tests/fuzz/run).
FUZZ_BUILD    ?= build-fuzz
FUZZ_SECONDS  ?= 60
FUZZ_PARALLEL ?= 1

fuzz:
	@scripts/install-deps --fuzz
	CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	      -DHDRFILM_FUZZ=ON -DHDRFILM_SANITIZE=address,undefined
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzzers
	tests/fuzz/run $(FUZZ_BUILD) $(FUZZ_SECONDS) $(FUZZ_PARALLEL)

bench:
	@scripts/install-deps --bench
	@$(MAKE) --no-print-directory build
	bench/run $(BIN)

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

clean:
	rm -rf $(BUILD) $(SAN_BUILD) $(FUZZ_BUILD) out
