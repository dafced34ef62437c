# Entry points. `make run` and `make test` are the README's two commands.
JOBS        ?= $(shell nproc)
BUILD_DIR   ?= build
ASAN_DIR    ?= build-asan
OUT_DIR     ?= out
CMAKE_FLAGS ?=

.PHONY: setup build run test test-replay test-sanitize test-ros test-slurm bench ci clean

setup:
	bash scripts/setup.sh

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: setup $(BUILD_DIR)/CMakeCache.txt
	cmake --build $(BUILD_DIR) -j $(JOBS)

# The main job: one simulated forest flight with its picture and metrics.
run: build
	$(BUILD_DIR)/arcnav fly --scene forest --density 0.075 --speed 3 \
	  --planner forward_arc --seed 1 --out $(OUT_DIR)/fly

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The replay page in headless Chromium alone (also part of `make test`, as ctest
# replay_page_test). SCREENSHOTS=docs rewrites the screenshots docs/replay.md shows.
test-replay: build
	node web/test/replay_page_test.mjs --arcnav $(BUILD_DIR)/arcnav \
	  --bundle $(BUILD_DIR)/web/replay.js --work $(BUILD_DIR)/web/replay_page_test_tmp \
	  $(if $(SCREENSHOTS),--screenshots $(SCREENSHOTS))

# The test suite once more under AddressSanitizer + UndefinedBehaviorSanitizer.
test-sanitize: setup
	cmake -S . -B $(ASAN_DIR) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
	  -DARCNAV_SANITIZE=ON -DARCNAV_BUILD_BENCHMARKS=OFF -DARCNAV_BUILD_CLI=OFF $(CMAKE_FLAGS)
	cmake --build $(ASAN_DIR) -j $(JOBS)
	cd $(ASAN_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS)

# The ROS 1 node (ros/arcnav_ros): its unit tests and the integration tests with a real
# roscore (a forest flight to the goal; odometry lost mid-flight -> committed stop).
ROS_DIR ?= build-ros
test-ros:
	ARCNAV_WITH_ROS=1 bash scripts/setup.sh
	cmake -S . -B $(ROS_DIR) -DCMAKE_BUILD_TYPE=Release -DARCNAV_WITH_ROS=ON \
	  -DARCNAV_BUILD_BENCHMARKS=OFF -DARCNAV_BUILD_CLI=OFF $(CMAKE_FLAGS)
	cmake --build $(ROS_DIR) -j $(JOBS) --target arcnav_node arcnav_sim_bridge arcnav_ros_check ros_logic_test
	cd $(ROS_DIR)/ros/arcnav_ros && ctest --output-on-failure --no-tests=error

# Campaigns on a real single-node Slurm (scripts/slurm/test-slurm): a job array of shards, one
# task killed and requeued, the merge checked and compared with --jobs 2. Installs Slurm and
# munge from Debian first; starts and stops its own private daemons.
test-slurm:
	ARCNAV_WITH_SLURM=1 bash scripts/setup.sh
	@test -f $(BUILD_DIR)/CMakeCache.txt || cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	cmake --build $(BUILD_DIR) -j $(JOBS) --target arcnav
	bash scripts/slurm/test-slurm $(BUILD_DIR)/arcnav

bench: build
	$(BUILD_DIR)/arcnav bench

ci: test test-sanitize

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR)
