#!/usr/bin/env bash
# Idempotent set-up on Debian 12/13: system packages for FEniCSx, then a venv that
# sees them, then the project (editable) with its pure-Python dependencies.
# pip is constrained to the system's numpy/scipy/h5py/matplotlib: the Debian builds
# of DOLFINx, petsc4py and h5py are compiled against the system numpy.
set -euo pipefail
cd "$(dirname "$0")/.."

DEB_PKGS="python3-dolfinx python3-petsc4py python3-h5py python3-meshio python3-scipy \
python3-matplotlib python3-pytest python3-venv python3-dev gcc"
missing=""
for p in $DEB_PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "installing Debian packages:$missing"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi

SYS_PY=/usr/bin/python3
if [ ! -x .venv/bin/python ]; then
  "$SYS_PY" -m venv --system-site-packages .venv
fi

# Pin what the Debian builds are compiled against to the system's versions.
"$SYS_PY" - > .venv/constraints.txt <<'PY'
import importlib.metadata as md
for name in ("numpy", "scipy", "h5py", "matplotlib", "pytest"):
    try:
        print(f"{name}=={md.version(name)}")
    except md.PackageNotFoundError:
        pass
PY
.venv/bin/python -m pip install -q --disable-pip-version-check --no-build-isolation \
  -c .venv/constraints.txt -e ".[dev]"
.venv/bin/python -c "import dolfinx, petsc4py, numpy; print('dolfinx', dolfinx.__version__, 'numpy', numpy.__version__)"
