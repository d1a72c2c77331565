#!/usr/bin/env bash
# The core on MCU targets (issue 21), run by .ci/run after the host no_std build:
#  1. qtra-core --no-default-features built for riscv32imac-unknown-none-elf,
#     and for thumbv7em-none-eabihf (Cortex-M4F/M7) as the firmware's
#     dependency in step 2;
#  2. examples/firmware flown on QEMU mps2-an386 (Cortex-M4F, semihosting):
#     its trajectory must equal the host reference's bit for bit;
#     the same on mps2-an500 (Cortex-M7) built for its double-precision FPU;
#  3. the firmware's instructions per closed-loop step (QEMU -icount) and its
#     flash, RAM and stack, printed for BENCHMARKS.md.
# rustup cannot fetch targets on these machines, so this uses Debian's
# rustc-web with rust-web-src and `-Z build-std=core` (RUSTC_BOOTSTRAP lets a
# stable compiler take the -Z flag). With rustup targets, see the README.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT="$PWD"

updated=0
install() {
    echo "== apt-get install $*"
    if [ "$updated" -eq 0 ]; then apt-get update -qq; updated=1; fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" > /dev/null
}
need=()
[ -x /usr/bin/rustc ] || need+=(rustc-web)
[ -x /usr/bin/cargo ] || need+=(cargo-web)
dpkg -s rust-web-src > /dev/null 2>&1 || need+=(rust-web-src)
# rust-lld, which links bare-metal targets (only a Recommends of rustc-web).
[ -L /usr/bin/rust-lld ] || need+=(rust-web-llvm)
command -v qemu-system-arm > /dev/null || need+=(qemu-system-arm)
if [ "${#need[@]}" -gt 0 ]; then install "${need[@]}"; fi
# rust-lld is a link to an lld-N that rust-web-llvm does not pull in.
if ! /usr/bin/rust-lld -flavor gnu --version > /dev/null 2>&1; then
    install "$(basename "$(readlink /usr/bin/rust-lld)")"
fi

export RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1
CARGO=/usr/bin/cargo
# Away from the host build's target/ so it never rebuilds or clobbers it.
export CARGO_TARGET_DIR="$ROOT/target/mcu"

# thumbv7em-none-eabihf: the firmware builds below compile all of qtra-core
# (--no-default-features) for it, twice; riscv32imac has no firmware here.
for target in riscv32imac-unknown-none-elf; do
    echo "== qtra-core --no-default-features for $target"
    start=$SECONDS
    "$CARGO" build --quiet -p qtra-core --no-default-features --target "$target" -Z build-std=core
    echo "   built in $((SECONDS - start)) s"
done

echo "== examples/firmware: host reference"
(cd examples/firmware && "$CARGO" build --quiet --release --bin host)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$CARGO_TARGET_DIR/release/host" > "$work/host.out"
lines=$(wc -l < "$work/host.out")
[ "$lines" -gt 0 ] || { echo "FAIL: the host reference printed nothing"; exit 1; }
size="$(command -v llvm-size || ls /usr/lib/llvm-*/bin/llvm-size 2>/dev/null | tail -n 1 || true)"

# firmware KEY NAME BOARD RUSTFLAGS: builds the firmware with RUSTFLAGS (in
# target directory firmware-KEY), runs it on QEMU board BOARD, checks its
# trajectory against the host's and prints its cost.
firmware() {
    local name="$2" board="$3" flags="$4" dir="$CARGO_TARGET_DIR/firmware-$1" start
    echo "== firmware, $name: build"
    start=$SECONDS
    (cd examples/firmware && CARGO_TARGET_DIR="$dir" RUSTFLAGS="$flags" \
        "$CARGO" build --quiet --release --bin firmware --target thumbv7em-none-eabihf -Z build-std=core)
    echo "   built in $((SECONDS - start)) s"
    local elf="$dir/thumbv7em-none-eabihf/release/firmware"
    echo "== firmware, $name: qemu-system-arm -M $board"
    start=$SECONDS
    # -icount shift=0: virtual time advances 1 ns per guest instruction, so
    # the firmware's SysTick readings count instructions (it calibrates the
    # ratio).
    timeout 600 qemu-system-arm -M "$board" -nographic -monitor none -serial none \
        -semihosting-config enable=on,target=native -icount shift=0,align=off \
        -kernel "$elf" > "$work/qemu.out"
    echo "   ran in $((SECONDS - start)) s"
    grep '^[0-9]' "$work/qemu.out" > "$work/qemu.traj" || true
    if ! cmp -s "$work/host.out" "$work/qemu.traj"; then
        echo "FAIL: the $name trajectory differs from the host's; first differences:"
        diff "$work/host.out" "$work/qemu.traj" | head -n 6 || true
        grep -v '^[0-9]' "$work/qemu.out" || true
        exit 1
    fi
    echo "   trajectory: $lines samples of x_k and u_k, bit for bit equal to the host run"
    awk '
        /^calibration/ { per_tick = $3 / $5 }
        /^cost/ { printf "   %-12s %9.0f instructions per closed-loop step (%d steps)\n", $2, $6 * per_tick / $4, $4 }
        /^stack/ { printf "   stack    %9d bytes at most\n", $2 }
        END { if (per_tick == 0) { print "FAIL: no calibration line"; exit 1 } printf "   (%.3f instructions per SysTick tick)\n", per_tick }
    ' "$work/qemu.out"
    if [ -n "$size" ]; then
        "$size" -A "$elf" | awk '
            $1 == ".vector_table" || $1 == ".text" || $1 == ".rodata" { flash += $2 }
            $1 == ".data" { flash += $2; ram += $2 }
            $1 == ".bss" || $1 == ".uninit" { ram += $2 }
            END { printf "   flash %d bytes, static RAM %d bytes (llvm-size -A)\n", flash, ram }'
    fi
}

# The eabihf target's FPU is single precision (Cortex-M4F): f64 in software.
firmware m4f "Cortex-M4F, f64 in software" mps2-an386 ""
# A Cortex-M7 with its double-precision FPU (FPv5-D16, which target-cpu
# enables): f64 in hardware. Its VMLA.F64 rounds the product before adding
# (it is not fused), so the trajectory must still match.
firmware m7 "Cortex-M7, f64 on the FPU" mps2-an500 "-C target-cpu=cortex-m7"
