#!/usr/bin/env bash
# The whole `retarget` pipeline on the GPU machine, CUDA against CPU, per stage, from --report.
#   [BACKENDS="cuda cpu"] cuda/bench/pipeline_on_gpu.sh RETARGET_BINARY OUT_DIR PHOTO...
set -uo pipefail
bin=$1 out=$2
shift 2
mkdir -p "$out"
for photo in "$@"; do
  name=$(basename "${photo%.*}")
  for backend in ${BACKENDS:-cuda cpu}; do
    report="$out/${name}_${backend}.json"
    t0=$(date +%s%N)
    "$bin" "$photo" -o "$out/${name}_${backend}.png" --width 50% --backend "$backend" --report "$report" \
      --overwrite -q || { echo "$name $backend: failed"; continue; }
    t1=$(date +%s%N)
    python3 - "$report" "$name" "$backend" "$(( (t1 - t0) / 1000000 ))" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
st = " ".join(f"{s['stage']}={s['ms']/1000:.2f}" for s in r["stages"])
print(f"{sys.argv[2]} {r['input']['width']}x{r['input']['height']} -> {r['output']['width']} "
      f"[{r.get('backend')} {r.get('backend_device','')}] wall {int(sys.argv[4]) / 1000:.2f} s: {st}")
for l in r.get("backend_levels", []):
    print(f"   level exemplar {l['exemplar']} {l['path']}: search device {l['search_device_ms']:.1f} ms, "
          f"search {l['search_ms']:.1f} ms, vote {l['vote_ms']:.1f} ms, {l['search_tflops']:.1f} TFLOP/s")
PY
  done
done
