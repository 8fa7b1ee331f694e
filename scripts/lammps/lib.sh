# Shell functions shared by scripts/bench-vs-lammps.sh and scripts/cross-check-lammps.sh
# (sourced; they use the caller's say/die).

# ensure_lammps LMP: install Debian's lammps package when LMP is not on PATH.
ensure_lammps() {
    local lmp=$1 sudo=""
    command -v "$lmp" >/dev/null && return 0
    say "== $lmp not found: installing Debian's lammps package"
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null || die "not root and no sudo: install lammps (apt-get install lammps)"
        sudo=sudo
    fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq lammps
    command -v "$lmp" >/dev/null || die "lammps installed but no '$lmp' on PATH (dpkg -L lammps | grep bin)"
}

# lammps_version LMP: e.g. "29 Sep 2021 - Update 2"
lammps_version() {
    "$1" -h 2>/dev/null | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p' | head -1 || true
}
