# hdrfilm -- a thin wrapper over CMake (as OpenImageIO's Makefile is).
#
#   make            build (into build/)
#   make demo       install missing packages, build, run the pipeline on data/
#   make test       install missing packages, build, run every test
#   make bench      speed and error, against oiiotool where installed
#   make install PREFIX=/opt/hdrfilm

BUILD  ?= build
PREFIX ?= /usr/local
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)
BIN     = $(BUILD)/bin
GENERATOR = $(shell command -v ninja >/dev/null 2>&1 && echo Ninja || echo "Unix Makefiles")

SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c

.PHONY: all build deps demo test bench install clean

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

bench:
	@scripts/install-deps --bench
	@$(MAKE) --no-print-directory build
	bench/run $(BIN)

install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

clean:
	rm -rf $(BUILD) out
