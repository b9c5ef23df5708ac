# gvio: `make demo` and `make test` do everything on a fresh Debian machine.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: setup configure build test demo bench asan test-sanitize fuzz clean format install

# cmake --install into PREFIX (default /usr/local): bin/gvio, share/gvio, the CMake package.
PREFIX ?= /usr/local

setup:
	@bash scripts/setup.sh

configure: setup
	@cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS) > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The demo builds only the gvio binary (not the tests and benchmarks).
demo: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target gvio
	@$(BUILD_DIR)/bin/gvio demo

bench: build
	@bash bench/run_benchmarks.sh $(BUILD_DIR)

asan: setup
	@cmake --preset debug-asan > /dev/null
	@cmake --build --preset debug-asan -j $(JOBS)
	@ctest --preset debug-asan -j $(JOBS)

# The parser tests, fuzz replays and pipeline thread tests under ASan+UBSan (build-san/).
test-sanitize:
	@bash scripts/test_sanitize.sh

# libFuzzer on every parser (clang, ASan+UBSan): FUZZ_SECONDS each (default 60); fuzz/README.md.
fuzz:
	@bash scripts/fuzz.sh

install: build
	@cmake --install $(BUILD_DIR) --prefix $(PREFIX)

format:
	@find gvio apps bench -name '*.cpp' -o -name '*.hpp' | xargs clang-format -i

clean:
	@rm -rf $(BUILD_DIR) build-asan build-san build-fuzz $(BUILD_DIR).configure.log build-fuzz.configure.log
