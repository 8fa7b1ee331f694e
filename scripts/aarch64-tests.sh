#!/usr/bin/env bash
# The kernel's aarch64 backends (NEON and portable) against the pinned golden
# hashes, the scalar reference and each other, on an x86-64 machine: a cross
# build run under qemu-user.
#
# usage: scripts/aarch64-tests.sh          (TARGET_DIR=target-aarch64 by default)
#
# Needs rustup's aarch64-unknown-linux-gnu standard library and Debian's
# gcc-aarch64-linux-gnu (linker, and the C compiler of bundled SQLite) and
# qemu-user; installs whichever is missing (apt-get as root). The release build
# of the library takes about 25 minutes on 2 cores (4 for x86-64); the tests,
# under emulation, about 90 s.
set -euo pipefail
cd "$(dirname "$0")/.."
die() { printf 'aarch64-tests: %s\n' "$*" >&2; exit 1; }
as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo -n "$@"; fi; }

rustup target list --installed | grep -qx aarch64-unknown-linux-gnu \
    || rustup target add aarch64-unknown-linux-gnu \
    || die "cannot add the aarch64-unknown-linux-gnu target (rustup target add)"
if ! command -v aarch64-linux-gnu-gcc >/dev/null || ! command -v qemu-aarch64 >/dev/null; then
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc-aarch64-linux-gnu qemu-user
fi
command -v aarch64-linux-gnu-gcc >/dev/null && command -v qemu-aarch64 >/dev/null \
    || die "gcc-aarch64-linux-gnu and qemu-user are needed"

export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
export CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
export CARGO_TARGET_DIR=${TARGET_DIR:-target-aarch64}
# The one test binary (tests/tests.rs), filtered to the modules of the three
# files (libtest runs the tests whose names contain any filter).
cargo test --release --target aarch64-unknown-linux-gnu --test tests -- --nocapture \
    engine::golden:: engine::reference_laws:: engine::backends::
