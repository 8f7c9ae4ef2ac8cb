#!/usr/bin/env bash
# Builds cuda/ standalone on the GPU machine, runs the CUDA tests and the synthesis benchmark, and
# leaves the logs in $OUT (or ./gpu-logs). GoogleTest and the input photos come from DEPS (an
# ignored folder carried along: gtest/ with include/ and lib/, data/*.ppm).
#   cuda/bench/run_on_gpu.sh [DEPS] [tests|bench|all]
set -uo pipefail
deps=${1:-build-devdeps}; what=${2:-all}
out=${OUT:-gpu-logs}; mkdir -p "$out"
b=/tmp/retarget-cuda-build
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | tee "$out/gpu.txt"
t0=$(date +%s)
cmake -S cuda -B $b -G Ninja -DCMAKE_BUILD_TYPE=Release -DRETARGET_CUDA_ARCHITECTURES=90 \
  -DGTest_DIR="$PWD/$deps/gtest/lib/x86_64-linux-gnu/cmake/GTest" -DCMAKE_POLICY_VERSION_MINIMUM=3.5 >"$out/build.log" 2>&1 &&
  cmake --build $b -j16 >>"$out/build.log" 2>&1 || { tail -40 "$out/build.log"; exit 1; }
echo "build: $(( $(date +%s) - t0 )) s"
cuobjdump -sass $b/libretarget_cuda.a 2>/dev/null | grep -oE "\b(HMMA|FFMA|FMUL|FADD|LDS|LDSM|LDGSTS|LDG)(\.[A-Z0-9]+)*" | sort | uniq -c | sort -rn | head -20 >"$out/sass.txt"
if [ "$what" != bench ]; then
  RETARGET_CUDA_TEST_PPM="$deps/data/photo500.ppm" timeout ${TEST_TIMEOUT:-240} stdbuf -oL $b/retarget_cuda_tests >"$out/tests.log" 2>&1
  echo "tests rc=$?"; grep -E "^\[ |FAILED|Failure|Expected|Which is|PASSED|SKIPPED \]" "$out/tests.log" | grep -v "^\[ RUN" | head -80
fi
if [ "$what" != tests ]; then
  timeout ${BENCH_TIMEOUT:-270} $b/bench_cuda_synthesis --photo500 "$deps/data/photo500.ppm" --photo2048 "$deps/data/photo2048.ppm" \
    ${BENCH_ARGS:---cpu --runs 5} >"$out/bench.log" 2>&1
  echo "bench rc=$?"; cat "$out/bench.log"
fi
