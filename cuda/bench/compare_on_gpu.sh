#!/usr/bin/env bash
# On the GPU machine: a branch's binaries (new/) against main's (bin/) from one bundle
# (NEW_BUILD=… cuda/bench/bundle_for_gpu.sh BUILD .device/bundle), most important first, so that a
# run cut short still answers: main's auto-backend test, the branch's benchmark and CUDA tests,
# main's benchmark, the branch's benchmark again, main's CUDA tests, then the branch's whole
# pipeline on the bundle's photos (CUDA only). Logs in $OUT.
#   cuda/bench/compare_on_gpu.sh [BUNDLE.tar.xz]    (default .device/bundle.tar.xz)
set -u
tar xJf "${1:-.device/bundle.tar.xz}" -C /tmp
B=/tmp/bundle out=${OUT:-gpu-logs}
mkdir -p "$out"
export LD_LIBRARY_PATH=$B/lib RETARGET_CUDA_TEST_PPM=$B/data/photo500.ppm
nvidia-smi -L | tee "$out/gpu.txt"
bench() {
  echo "== $1"
  timeout 70 "$B/$1/bench_cuda_synthesis" --photo500 "$B/data/photo500.ppm" --photo2048 "$B/data/photo2048.ppm" --runs 2
}
# tests DIR LOG [gtest options]: DIR's CUDA tests into $out/tests_LOG.log
tests() {
  local log=$out/tests_$2.log
  timeout 90 "$B/$1/retarget_cuda_tests" "${@:3}" >"$log" 2>&1
  echo "tests $1 rc=$?" | tee -a "$log"
  grep -E "^\[ auto|FAILED|Failure|PASSED|SKIPPED \]" "$log" | head -20
}
tests bin auto --gtest_filter='CudaSynthesis.Automatic*:CudaFactory.*:CudaPathChoice.*'
bench new >"$out/bench.log" 2>&1
grep -E "TFLOP|total" "$out/bench.log" | head -8
tests new new
{ bench bin; bench new; } >>"$out/bench.log" 2>&1
grep -E "==|TFLOP|total" "$out/bench.log"
tests bin bin
BACKENDS=cuda timeout 120 bash "$(dirname "$0")/pipeline_on_gpu.sh" "$B/new/retarget" "$out/pipeline" "$B"/photos/* \
  | tee "$out/pipeline.log"
