#!/usr/bin/env bash
# Compatibility check in a Debian chroot: `make test` and `make demo` of the current commit
# on another Debian suite, printed beside the same run on this machine.
#
#   scripts/compat.sh SUITE        SUITE: trixie (Debian 13, DOLFINx 0.9) or sid (unstable)
#
# Needs root (debootstrap, chroot, mounts) and debootstrap.  The chroot is built once from
# this machine's Debian mirror and cached outside the repository in
# ${COMPAT_CACHE:-/var/cache/fem_mooring-compat}/SUITE; the system packages are installed
# into it by scripts/setup.sh on the first run and kept.  Every run clones the current commit
# (HEAD: uncommitted changes are not part of the check) into the chroot, so the check sees what
# a new clone sees.  The host's CA bundle, pip configuration and proxy variables are copied in
# so that apt and pip reach the same servers as on this machine.
#
# Environment: COMPAT_CACHE (cache root), COMPAT_MIRROR (Debian mirror URL; default: the
# first .../debian URI of /etc/apt/sources.list*), COMPAT_HOST=0 (skip the run on this
# machine; its logs are cached per commit otherwise), COMPAT_TARGETS (default "test demo").
set -euo pipefail

main() {  # the whole script, parsed before it runs (an edit during a run cannot derail it)
cd "$(dirname "$0")/.."
REPO=$(pwd)

SUITE=${1:?usage: scripts/compat.sh SUITE (trixie | sid)}
case "$SUITE" in
  debian13) SUITE=trixie ;;
  unstable) SUITE=sid ;;
esac
CACHE=${COMPAT_CACHE:-/var/cache/fem_mooring-compat}
ROOT=$CACHE/$SUITE
TARGETS=${COMPAT_TARGETS:-test demo}
COMMIT=$(git rev-parse HEAD)
SHORT=$(git rev-parse --short HEAD)
LOGS=$REPO/results/compat/$SUITE
mkdir -p "$CACHE" "$LOGS"

exec 9> "$CACHE/$SUITE.lock"
flock -n 9 || { echo "compat.sh: another check of $SUITE is running ($CACHE/$SUITE.lock)" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "compat.sh: needs root (debootstrap, chroot)" >&2; exit 2; }
command -v debootstrap >/dev/null || {
  echo "compat.sh: debootstrap is missing (apt-get install debootstrap)" >&2; exit 2; }
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then
  echo "compat.sh: note: uncommitted changes are not checked (the chroot clones $SHORT)" >&2
fi

# ---------------------------------------------------------------- the mirror -------
mirror() {
  [ -n "${COMPAT_MIRROR:-}" ] && { echo "$COMPAT_MIRROR"; return; }
  local f u
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    u=$(grep -hoE '^(deb[[:space:]]+(\[[^]]*\][[:space:]]+)?|URIs:[[:space:]]*)[a-z]+://[^[:space:]]*/debian/?([[:space:]]|$)' "$f" \
      | grep -oE '[a-z]+://[^[:space:]]*/debian/?' | head -n1 || true)
    [ -n "$u" ] && { echo "${u%/}"; return; }
  done
  echo "http://deb.debian.org/debian"
}
MIRROR=$(mirror)

# ---------------------------------------------------------------- the chroot -------
if [ ! -f "$ROOT/.compat-bootstrap" ]; then
  echo "== debootstrap $SUITE from $MIRROR into $ROOT"
  rm -rf "$ROOT.tmp"
  debootstrap --variant=minbase --include=ca-certificates,git,make \
    "$SUITE" "$ROOT.tmp" "$MIRROR" > "$CACHE/$SUITE.debootstrap.log" 2>&1 || {
    tail -n 20 "$CACHE/$SUITE.debootstrap.log" >&2
    echo "compat.sh: debootstrap failed (log: $CACHE/$SUITE.debootstrap.log)" >&2; exit 1; }
  rm -rf "$ROOT"
  mv "$ROOT.tmp" "$ROOT"
  touch "$ROOT/.compat-bootstrap"
fi
echo "deb $MIRROR $SUITE main" > "$ROOT/etc/apt/sources.list"
if [ "$SUITE" = sid ]; then
  # unstable's Release file may be past its Valid-Until date on a snapshot mirror
  echo 'Acquire::Check-Valid-Until "false";' > "$ROOT/etc/apt/apt.conf.d/99compat"
fi
cp /etc/resolv.conf "$ROOT/etc/resolv.conf" 2>/dev/null || true
cp /etc/hosts "$ROOT/etc/hosts" 2>/dev/null || true
if [ -f /etc/ssl/certs/ca-certificates.crt ]; then
  mkdir -p "$ROOT/usr/local/share/ca-certificates" "$ROOT/etc/ssl/certs"
  cp /etc/ssl/certs/ca-certificates.crt "$ROOT/usr/local/share/ca-certificates/host-bundle.crt"
  cp /etc/ssl/certs/ca-certificates.crt "$ROOT/etc/ssl/certs/ca-certificates.crt"
fi
[ -f /etc/pip.conf ] && cp /etc/pip.conf "$ROOT/etc/pip.conf"
for d in "$HOME/.config/pip" "$HOME/.pip"; do
  if [ -d "$d" ]; then
    mkdir -p "$ROOT/root/$(dirname "${d#"$HOME"/}")"
    cp -r "$d" "$ROOT/root/${d#"$HOME"/}"
  fi
done

MOUNTS=()
cleanup() {
  local i
  for ((i = ${#MOUNTS[@]} - 1; i >= 0; i--)); do umount -l "${MOUNTS[i]}" 2>/dev/null || true; done
}
trap cleanup EXIT
mnt() {  # mnt TARGET mount-args...  (a mount already there is used and left alone)
  local t=$ROOT$1; shift
  mkdir -p "$t"
  mountpoint -q "$t" && return 0
  mount "$@" "$t"
  MOUNTS+=("$t")
}
mnt /proc -t proc proc
mnt /sys -t sysfs sysfs
mnt /dev --bind /dev
mnt /dev/pts --bind /dev/pts
mnt /dev/shm -t tmpfs tmpfs

# A complete, minimal environment: HOME for Open MPI 5, plus the host's proxy and pip settings.
CENV=(HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
  LANG=C.UTF-8 TERM=dumb DEBIAN_FRONTEND=noninteractive
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1)
while IFS='=' read -r name value; do
  case "$name" in
    http_proxy | https_proxy | no_proxy | HTTP_PROXY | HTTPS_PROXY | NO_PROXY | ALL_PROXY | all_proxy \
      | PIP_INDEX_URL | PIP_EXTRA_INDEX_URL | PIP_TRUSTED_HOST | PIP_DEFAULT_TIMEOUT | PIP_CERT \
      | PIP_DISABLE_PIP_VERSION_CHECK | REQUESTS_CA_BUNDLE | SSL_CERT_FILE | CURL_CA_BUNDLE)
      CENV+=("$name=$value") ;;
  esac
done < <(env)
hostpy() { bash -c "$1"; }
inchroot() { chroot "$ROOT" /usr/bin/env -i "${CENV[@]}" bash -c "$1"; }

if [ ! -f "$ROOT/.compat-ca" ]; then
  inchroot "update-ca-certificates >/dev/null 2>&1 || true"
  cp /etc/ssl/certs/ca-certificates.crt "$ROOT/etc/ssl/certs/ca-certificates.crt"
  touch "$ROOT/.compat-ca"
fi

# A run killed during a JIT compile leaves a .c without its .so in the FFCx cache, and FFCx
# then waits for that compile until it times out; under the lock no compile is in flight.
for c in "$ROOT"/root/.cache/fenics/*.c; do
  [ -e "$c" ] || continue
  compgen -G "${c%.c}*.so" >/dev/null || rm -f "$c"
done

# ------------------------------------------------------------- the checkout -------
echo "== $SUITE: clone $SHORT into $ROOT/build/fem_mooring"
rm -rf "$ROOT/build/fem_mooring"
mkdir -p "$ROOT/build"
git clone -q --no-hardlinks "$REPO" "$ROOT/build/fem_mooring"
git -C "$ROOT/build/fem_mooring" checkout -q "$COMMIT"

run_targets() {  # run_targets LABEL LOGDIR RUNNER PREFIX SRC: RUNNER "PREFIX make TARGET" in SRC
  local label=$1 logdir=$2 runner=$3 prefix=$4 src=$5 t rc
  for t in $TARGETS; do
    echo "== $label: make $t (log: $logdir/$t.log)"
    set +e
    "$runner" "$prefix make $t" > "$logdir/$t.log" 2>&1
    rc=$?
    set -e
    echo "$rc" > "$logdir/$t.rc"
    echo "   exit $rc"
    if [ "$t" = demo ]; then  # the demo's summary, for the side-by-side table
      rm -f "$logdir/demo-summary.json"
      [ -f "$src/results/demo/summary.json" ] && cp "$src/results/demo/summary.json" "$logdir/demo-summary.json"
    fi
  done
}
# the chroot: apt (via scripts/setup.sh) keeps its packages in the cached chroot
run_targets "$SUITE" "$LOGS" inchroot "cd /build/fem_mooring &&" "$ROOT/build/fem_mooring"

# this machine, same commit, in a clean clone (cached per commit)
HOSTLOGS=$CACHE/host/$COMMIT
if [ "${COMPAT_HOST:-1}" != 0 ] && [ ! -f "$HOSTLOGS/done" ]; then
  mkdir -p "$HOSTLOGS"
  rm -rf "$CACHE/host/src"
  git clone -q "$REPO" "$CACHE/host/src"
  git -C "$CACHE/host/src" checkout -q "$COMMIT"
  hostrun() { (cd "$CACHE/host/src" && env HOME="$HOME" bash -c "$1"); }
  run_targets "host" "$HOSTLOGS" hostrun "" "$CACHE/host/src"
  touch "$HOSTLOGS/done"
fi

# ------------------------------------------------------------------ summary -------
versions() {  # versions RUNNER
  "$1" "/usr/bin/python3 -c 'import dolfinx, petsc4py, numpy, sys; \
print(\"python\", sys.version.split()[0], \"dolfinx\", dolfinx.__version__, \
\"petsc4py\", petsc4py.__version__, \"numpy\", numpy.__version__)'" 2>/dev/null || echo "(versions n/a)"
}
summary() {  # summary LABEL LOGDIR [LABEL LOGDIR]: pytest lines, then the demo side by side
  python3 - "$@" <<'PY'
import json, re, sys
from pathlib import Path

KEYS = ("status", "T0_B", "T0_C", "tension_range_B", "tension_range_C", "surge_amplitude",
        "heave_amplitude", "pitch_amplitude", "phase_x", "steps")
args = sys.argv[1:]
runs = [(args[i], Path(args[i + 1])) for i in range(0, len(args), 2)]
def rc(d, t):
    f = d / f"{t}.rc"
    return f.read_text().strip() if f.exists() else "-"
def demo(d):  # results/demo/summary.json of the run, copied by run_targets
    f = d / "demo-summary.json"
    try:
        return json.loads(f.read_text()) if f.exists() else {}
    except ValueError:
        return {}
for label, d in runs:
    f = d / "test.log"
    lines = [ln for ln in f.read_text(errors="replace").splitlines()
             if re.match(r"^=+ .*(passed|failed|error).* in ", ln)] if f.exists() else []
    print(f"{label}: make test exit {rc(d, 'test')}: {lines[-1].strip('= ') if lines else '-'}")
    if f.exists():
        for ln in f.read_text(errors="replace").splitlines():
            if ln.startswith(("FAILED ", "ERROR ")):
                print("    " + ln)
sums = [demo(d) for _, d in runs]
print("make demo " + ", ".join(f"{label} exit {rc(d, 'demo')}" for label, d in runs))
print(f"  {'':18}" + "".join(f"{label:>24}" for label, _ in runs))
for k in KEYS:
    vals = [s.get(k, "-") for s in sums]
    print(f"  {k:18}" + "".join(f"{v:>24.10g}" if isinstance(v, float) else f"{v!s:>24}" for v in vals))
PY
}
echo
echo "================ compatibility summary, commit $SHORT ================"
echo "$SUITE (chroot $ROOT): $(versions inchroot)"
if [ -f "$HOSTLOGS/done" ]; then
  echo "this machine ($(. /etc/os-release && echo "$PRETTY_NAME")): $(versions hostpy)"
  summary "$SUITE" "$LOGS" "this machine" "$HOSTLOGS"
else
  summary "$SUITE" "$LOGS"
fi
fail=0
for t in $TARGETS; do [ "$(cat "$LOGS/$t.rc")" = 0 ] || fail=1; done
exit $fail
}

main "$@"
