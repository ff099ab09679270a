#!/usr/bin/env bash
# Install what satmd needs and is missing: Debian packages (scripts/debian-packages.txt)
# and the project virtualenv .venv (tools/requirements.txt, pinned), with satmd_tools
# importable from it. Fast and silent when all present; each first-run step says what it
# installs and roughly how long it takes, then how long it took.
#
#   scripts/bootstrap.sh --lcm-first   only the Debian packages and a .venv with the pinned lcm
#                                      wheel (what cmake and the C/C++ build need: its prefix,
#                                      lcm-gen, lcm.jar), so that the build can run beside the
#                                      rest of the install (make test's set-up, mk/test.mk)
set -euo pipefail
lcm_first=0
[ "${1:-}" = --lcm-first ] && lcm_first=1
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

say() { echo "bootstrap: $*"; }
took() { say "  done in $((SECONDS - $1)) s"; }
# logged WHAT CMD...: CMD with its output in $log (kept for the caller); on a failure the
# log's tail and one error line naming WHAT, and exit 1
logged() {
  local what=$1; shift
  log=$(mktemp -t satmd-bootstrap.XXXXXX)
  if ! "$@" >"$log" 2>&1; then
    tail -n 20 "$log" >&2
    say "error: $what failed (full log: $log)" >&2
    exit 1
  fi
}
# uv pip install ARGS... into .venv (logged). uv (pinned in tools/requirements.txt) installs
# the venv: the whole pinned set into a fresh venv in 3.0 s wall with a cold cache, against
# pip's 35 s wall, 31 s CPU. Its TLS roots: SSL_CERT_FILE when set, else the system's
# (--system-certs: a proxy's CA in /etc/ssl/certs works without SSL_CERT_FILE too); its
# index: PyPI, or UV_DEFAULT_INDEX (uv reads no pip.conf nor PIP_* variable)
venv_uv() {
  logged "uv pip install $*" .venv/bin/uv pip install --python .venv/bin/python --system-certs "$@"
}
# .venv (created with $py if missing, without pip: ensurepip's pip and setuptools cost
# 5.4 s of the set-up's critical path, and nothing here uses them) with the pinned uv in
# it. uv's binary is kept per machine ($cache/satmd/uv-VERSION/uv, copied into each new
# .venv); only the first checkout on a machine makes it: pip, in a throw-away venv,
# installs the pinned uv (~8 s)
need_uv() {
  [ -x .venv/bin/python ] || { say "  creating .venv with $py"; "$py" -m venv --without-pip .venv; }
  local pin ver; pin=$(grep -E '^uv==' tools/requirements.txt); ver=${pin#uv==}
  [ "$(.venv/bin/uv --version 2>/dev/null | cut -d' ' -f2)" = "$ver" ] && return
  local keep="${XDG_CACHE_HOME:-${HOME:-/nonexistent}/.cache}/satmd/uv-$ver" tmp= part=
  if [ "$("$keep/uv" --version 2>/dev/null | cut -d' ' -f2)" != "$ver" ]; then
    tmp=$(mktemp -d -t satmd-uv.XXXXXX)
    say "  installing $pin with pip (once on this machine: kept in $keep)"
    logged "python -m venv (for pip)" "$py" -m venv "$tmp/venv"
    rm -f "$log"
    logged "pip install $pin" "$tmp/venv/bin/python" -m pip install --disable-pip-version-check --no-compile "$pin"
    rm -f "$log"
    # whole or not at all (a temporary name of its own, then a rename); a cache that cannot
    # be written only costs the next checkout the same pip install
    if mkdir -p "$keep" 2>/dev/null && part=$(mktemp "$keep/uv.XXXXXX" 2>/dev/null) &&
        cp "$tmp/venv/bin/uv" "$part" && chmod 755 "$part" && mv -f "$part" "$keep/uv"; then :
    else
      rm -f "$part"
      say "  note: cannot keep uv in $keep; using it from this install"
      keep=$tmp/venv/bin
    fi
  fi
  # a copy under a temporary name, then a rename: the install of the uv package replaces
  # it later, and a uv of this venv that is running keeps its own file
  cp "$keep/uv" .venv/bin/uv.new && mv -f .venv/bin/uv.new .venv/bin/uv
  if [ -n "$tmp" ]; then rm -rf "$tmp"; fi
}

pkgs=$(grep -v '^\s*#' scripts/debian-packages.txt | awk 'NF{print $1}')
# (one dpkg-query for the whole list: 0.04 s, where one per package took ~1 s on a loaded machine)
installed=" $({ dpkg-query -W -f='${Package} ${Status}\n' $pkgs 2>/dev/null || true; } |
  awk '$2 == "install" && $3 == "ok" && $4 == "installed" {printf "%s ", $1}') "
missing=()
for p in $pkgs; do
  [[ $installed == *" $p "* ]] || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  t0=$SECONDS
  say "installing ${#missing[@]} Debian packages with apt-get (first run: about 2-10 minutes" \
      "for the full list, mostly the ARM toolchain, QEMU and the JDK): ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  say "  apt-get update"
  $SUDO apt-get update -qq
  say "  apt-get install (one line per package as it is set up)"
  log=$(mktemp -t satmd-apt.XXXXXX)
  if ! DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends \
      "${missing[@]}" 2>&1 | tee "$log" | awk '/^Setting up /{print "bootstrap:   " $3; fflush()}'; then
    tail -n 20 "$log" >&2
    say "error: apt-get install of ${missing[*]} failed (full log: $log)" >&2
    exit 1
  fi
  rm -f "$log"
  took "$t0"
fi

# Python: prefer the interpreter on PATH (3.11 on the dev image), fall back to Debian's.
py=${PYTHON:-python3}
stamp=.venv/.requirements.sha
want=$(sha256sum tools/requirements.txt | cut -d' ' -f1)
if [ $lcm_first = 1 ]; then
  if [ "$(cat $stamp 2>/dev/null)" != "$want" ] && ! .venv/bin/python -c 'import lcm' 2>/dev/null; then
    t0=$SECONDS
    pin=$(grep -E '^lcm==' tools/requirements.txt)
    say "preparing .venv: $pin first (all cmake and the C/C++ build need; the other packages" \
        "install beside the build)"
    need_uv
    venv_uv "$pin"
    rm -f "$log"
    took "$t0"
  fi
  exit 0
fi
if [ ! -x .venv/bin/python ] || [ "$(cat $stamp 2>/dev/null)" != "$want" ]; then
  t0=$SECONDS
  n=$(grep -cE '^[A-Za-z0-9]' tools/requirements.txt)
  say "preparing .venv: $n pinned Python packages from tools/requirements.txt (numpy, scipy," \
      "matplotlib, pandas, pyarrow, dask, lcm, ...; first run: about 10-40 s, ~600 MB)"
  # no bytecode compiled here: each module is compiled by the first process that imports
  # it, which writes its bytecode (make and ./satmd do not pass PYTHONDONTWRITEBYTECODE on).
  # Compiling site-packages ahead cost 16 s of CPU (compileall on both cores, without the
  # packages' own tests), ~9 s of the set-up's wall time; an import of what the tools use,
  # compiling it, 7.8 s of CPU
  need_uv
  venv_uv -r tools/requirements.txt
  # uv's " + name==version" lines, one line for all
  { grep -E '^ \+ ' "$log" || true; } | awk '{printf "%s%s", (NR > 1 ? ", " : "bootstrap:   installed "), $2} END {if (NR) print ""}'
  rm -f "$log"
  echo "$want" > "$stamp"
  took "$t0"
fi

# `import satmd_tools` from the venv's Python without PYTHONPATH (the package stays in
# tools/, edits take effect at once): a .pth file naming a checkout's tools folder. A venv
# shared by several checkouts (worktrees) keeps the first one's, while it exists.
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
pth="$site/satmd_tools.pth"
if [ ! -f "$pth" ] || [ ! -d "$(cat "$pth")/satmd_tools" ]; then
  say "making satmd_tools importable from .venv ($pth -> $root/tools)"
  echo "$root/tools" > "$pth"
fi

# the dashboard page's JavaScript (tools/web/package.json, pinned; served from
# tools/web/node_modules by satmd_tools.live.dashboard: the page fetches nothing at run time)
web=tools/web
wstamp=$web/node_modules/.lock.sha
wwant=$(sha256sum $web/package-lock.json | cut -d' ' -f1)
if [ "$(cat $wstamp 2>/dev/null)" != "$wwant" ]; then
  t0=$SECONDS
  if ! command -v npm >/dev/null; then
    say "installing Debian's npm (for the dashboard's pinned uplot package)"
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends npm >/dev/null
  fi
  say "installing the dashboard's JavaScript (npm ci in $web: uplot, pinned)"
  (cd $web && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  echo "$wwant" > "$wstamp"
  took "$t0"
fi
