# Sourced by scripts/slurm-*.sh: build sweep, start a throw-away local Slurm
# cluster in a fresh folder ($work), stop it and remove the folder on exit.
# Sets S (the sweep binary), work, SLURM_LOCAL_DIR, SLURM_CONF; defines
# samples_hash DB (SHA-256 of every sample row, as CSV, first 16 hex digits).
#   source scripts/slurm/session.sh NAME
cargo build --release -q
S=$PWD/target/release/sweep
work=$(mktemp -d "/tmp/sweep-slurm-$1.XXXXXX")
chmod 755 "$work"   # the daemons run as their own users
export SLURM_LOCAL_DIR=$work/cluster
scripts/slurm/local-cluster.sh start >/dev/null 2>&1
export SLURM_CONF=$SLURM_LOCAL_DIR/etc/slurm.conf
trap 'scripts/slurm/local-cluster.sh stop >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
samples_hash() {
  "$S" query --db "$1" --format csv "SELECT * FROM samples ORDER BY job_id, step" | sha256sum | cut -c1-16
}
