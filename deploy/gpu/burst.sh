#!/usr/bin/env bash
# The GPU burst for a lent device machine: the model's forward and train step per sample, `cpu` and `paper`
# presets on the cpu grid, then `paper` on its own grid (paper_hdl64), on the GPU (`wgpu`) and on the same
# machine's CPU (`flex`), in one call, each printed with its time.
#
#   bash deploy/gpu/burst.sh pack     # here, before the device starts: the wgpu build (about 20 min on 2 cores),
#                                     # stripped and gzipped into data/gpu/ with the libpython it links (~40 MB)
#   run tool: command "bash deploy/gpu/burst.sh run", carry ["data/gpu"], timeout_s 540
#
# Why a packed binary: the device reaches no network, so it cannot fetch crates, and `carry` holds 64 MiB.
# Why wgpu: the `cuda` feature cannot be built where only the package registries are reachable (see README,
# "Model backends"). CUBECL_WGPU_DEFAULT_DEVICE picks the discrete GPU, so that a device without a Vulkan
# driver fails in one line instead of timing Mesa's software rasterizer.
# `run` tees everything to $OUT/burst.txt and exits with the GPU run's status.
set -euo pipefail
cd "$(dirname "$0")/../.."
case "${1:-}" in
pack)
    cargo build -p harness --features wgpu
    mkdir -p data/gpu
    rm -f data/gpu/*
    strip -o data/gpu/harness target/debug/harness
    gzip -f data/gpu/harness
    for lib in $(ldd target/debug/harness | awk '/libpython/ {print $3}'); do
        gzip -c "$lib" > "data/gpu/$(basename "$lib").gz"
    done
    du -sh data/gpu
    ;;
run)
    out=${OUT:-/tmp/gpu-burst}
    mkdir -p "$out"
    exec > >(tee "$out/burst.txt") 2>&1
    if [ ! -f data/gpu/harness.gz ]; then
        echo "burst: data/gpu/harness.gz is missing: run 'bash deploy/gpu/burst.sh pack' here and carry data/gpu" >&2
        exit 2
    fi
    bin=$(mktemp -d)
    gunzip -c data/gpu/harness.gz > "$bin/harness"
    chmod +x "$bin/harness"
    for f in data/gpu/*.so*.gz; do
        [ -e "$f" ] && gunzip -c "$f" > "$bin/$(basename "${f%.gz}")"
    done
    export LD_LIBRARY_PATH="$bin${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    date -u
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 || echo "burst: no nvidia-smi"
    ls /usr/share/vulkan/icd.d /etc/vulkan/icd.d 2>&1 || true
    set +e
    export CUBECL_WGPU_DEFAULT_DEVICE='DiscreteGpu(0)'
    "$bin/harness" bench model --preset cpu,paper --backend wgpu --no-peer
    gpu=$?
    if [ $gpu -eq 0 ]; then
        # The paper preset on its own grid (250 x 400 x 700), the size it was designed for.
        "$bin/harness" bench model --preset paper --grid paper_hdl64 --backend wgpu --no-peer --warmup 1 --iters 3
        gpu=$?
    fi
    "$bin/harness" bench model --preset cpu,paper --backend flex --no-peer
    cpu=$?
    "$bin/harness" bench model --preset paper --grid paper_hdl64 --backend flex --no-peer --warmup 1 --iters 3
    echo "burst: wgpu exit $gpu, flex exit $cpu / $?"
    exit $gpu
    ;;
*)
    echo "usage: bash deploy/gpu/burst.sh pack|run" >&2
    exit 2
    ;;
esac
