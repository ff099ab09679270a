#!/usr/bin/env bash
# A throw-away Linux VM with a real kernel's SocketCAN, for `make test-vcan`.
#
# This machine's kernel has no CAN, so we boot Debian 12's own kernel (whose
# can, can-raw, can-dev and vcan modules are the ones a user's Debian box has)
# under qemu-system-x86_64 with TCG, from a busybox initramfs that carries our
# binaries, the shared libraries they need (ldd) and can-utils.
#
#   scripts/vm/vm.sh kernel                    fetch + unpack the kernel (cached), and its vmlinux
#                                              decompressed once (booted through its PVH entry)
#   scripts/vm/vm.sh image  [-o CPIO] [--python PY] [--tree PATH]... BIN...
#                                              initramfs with BIN... (rebuilt only if an input changed);
#                                              uncompressed (CPIO ending in .gz: gzip -1)
#        --python PY    the interpreter PY (its real path), its shared libraries and its standard
#                       library without tests, IDLE, tkinter, ensurepip, lib2to3, distutils, the
#                       build config and optimised (-O) bytecode; bash as well; python3 on PATH;
#                       every .py of the image compiled here by PY (the guest would compile
#                       what has no bytecode at each first import, on its emulated CPU)
#        --tree PATH    a file, symlink or directory copied at its own absolute path (without
#                       tests/ and __pycache__ of -O); e.g. tools/, the DBC, packages of a venv
#   scripts/vm/vm.sh run    [opts] SCRIPT      boot, run SCRIPT in the guest, propagate its exit code
#        --image CPIO   initramfs to boot (default: $VM_CACHE/initramfs.cpio)
#        --share DIR    host directory mounted read-write at /share in the guest (9p);
#                       SCRIPT is copied there, results are left there
#        --timeout S    hard wall-clock limit for the whole boot+run (default 300)
#        --smp N        guest CPUs (default 1: under TCG a second vCPU makes every wake-up
#                       of the other process a cross-CPU kick; measured lockstep round trip
#                       1.2 ms median at 1 vCPU vs 7.8 ms at 2 on this loaded 2-core host)
#        --mem MB       guest memory (default 768)
#        --hostfwd H:G  a network device for one TCP port: 127.0.0.1:H on this machine reaches
#                       port G of the guest's eth0 (10.0.2.15), e.g. a browser on the host
#                       driving a page served in the guest. qemu's user-mode network with
#                       restrict=on: "the guest will be isolated, i.e. it will not be able to
#                       contact the host and no guest IP packets will be routed over the host
#                       to the outside. This option does not affect any explicitly set
#                       forwarding rules" (qemu-system-x86_64(1), QEMU 7.2): the forwarded
#                       port is the only way in or out, and it listens on loopback only
#
# In the guest, /init loads the modules, mounts /proc /sys /dev /share, creates
# vcan0 with its txqueuelen raised *before* the link goes up (the default of 10
# frames overflows on a burst), runs `sh /share/<SCRIPT>` with cwd /share, writes
# its exit status to /share/vm.rc and powers off. The serial console (kernel log
# and the script's stdout/stderr) goes to stdout and to /share/console.log.
#
# No network device is given to the guest (unless --hostfwd: one forwarded loopback port,
# restrict=on): nothing can leave this machine.
# KVM is not used on purpose (it hangs on this host). The guest kernel is told to trust
# the TSC (tsc=reliable): with the default HPET clocksource every clock_gettime() is an
# emulated MMIO access, which the real-time loops do thousands of times a second.
# What the emulated CPU does not have to do (each costs the host's CPU under TCG): unpack the
# kernel (Debian's bzImage is xz: its vmlinux, decompressed once into the cache, is booted
# through its PVH entry point, CONFIG_PVH, the same kernel without its decompressor; the
# bzImage when that fails), inflate the initramfs (stored uncompressed: 128 MB copied by the
# kernel instead of 47 MB inflated), compile the Python files (compiled into the image), and
# run the speculative-execution mitigations (mitigations=off: retpolines, RSB filling and
# the usercopy barriers on every syscall and context switch of a guest that runs only our
# tests). Measured on this loaded host (qemu's CPU, one boot each): boot to the guest script
# 12.4 s (bzImage, gzip -1 image) -> 8.7 s (vmlinux, uncompressed image).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
VM_CACHE=${VM_CACHE:-$root/.cache/vm}
KPKG=${VM_KERNEL_PKG:-}          # e.g. linux-image-6.1.0-58-amd64; default: what linux-image-amd64 depends on
VCAN_TXQ=${VCAN_TXQ:-4096}

die() { echo "vm.sh: error: $*" >&2; exit 2; }
log() { echo "vm.sh: $*" >&2; }

kernel_pkg() {
  if [ -n "$KPKG" ]; then echo "$KPKG"; return; fi
  if [ -f "$VM_CACHE/kernel.pkg" ]; then cat "$VM_CACHE/kernel.pkg"; return; fi
  local p
  p=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/{print $2; exit}')
  [ -n "$p" ] || die "cannot resolve linux-image-amd64 (apt-get update needed?)"
  echo "$p"
}

# -> sets KDIR (unpacked package root) and KVER
cmd_kernel() {
  mkdir -p "$VM_CACHE"
  local pkg; pkg=$(kernel_pkg)
  KDIR=$VM_CACHE/$pkg
  if [ ! -f "$KDIR/.unpacked" ]; then
    log "fetching $pkg (once; cached in $VM_CACHE)"
    rm -rf "$KDIR" "$VM_CACHE"/"$pkg"_*.deb
    (cd "$VM_CACHE" && apt-get download "$pkg" >/dev/null 2>&1) || die "apt-get download $pkg failed"
    dpkg-deb -x "$VM_CACHE"/"$pkg"_*.deb "$KDIR"
    rm -f "$VM_CACHE"/"$pkg"_*.deb
    touch "$KDIR/.unpacked"
    echo "$pkg" > "$VM_CACHE/kernel.pkg"
  fi
  KVER=$(basename "$(ls -d "$KDIR"/lib/modules/*/ | head -1)")
  [ -f "$KDIR/boot/vmlinuz-$KVER" ] || die "no vmlinuz in $KDIR"
  KERNEL=$KDIR/boot/vmlinuz-$KVER
  local v=$KDIR/boot/vmlinux-$KVER
  if [ ! -f "$v" ] && [ ! -f "$v.none" ]; then vmlinux_of "$KERNEL" "$v" || : > "$v.none"; fi
  if [ -f "$v" ]; then KERNEL=$v; fi
}

# The bzImage's payload (xz, CONFIG_KERNEL_XZ) decompressed, if it is an ELF with a PVH entry
# (the Xen ELF note PHYS32_ENTRY, 18), which qemu -kernel boots directly
vmlinux_of() {
  local off
  off=$(LC_ALL=C grep -obUaP '\xfd7zXZ\x00' "$1" | head -1 | cut -d: -f1)
  [ -n "$off" ] || return 1
  tail -c +$((off + 1)) "$1" | xz -dcq > "$2.tmp" 2>/dev/null  # (trailing bytes after the stream)
  if [ "$(head -c 4 "$2.tmp" | od -An -c | tr -d ' ')" = '177ELF' ] &&
     readelf -n "$2.tmp" 2>/dev/null | grep -qiE 'type: \(0x00000012\)|PHYS32_ENTRY'; then
    mv "$2.tmp" "$2"; log "kernel: booting $(basename "$2") (decompressed once, PVH entry)"; return 0
  fi
  rm -f "$2.tmp"; log "kernel: no PVH vmlinux in $(basename "$1"), booting the bzImage"; return 1
}

# Module dependencies from each .ko's own modinfo section (no depmod here). The kernel's
# modules are listed once, by mod_index, in this shell (not in a $(...) subshell): a find over
# its ~4000 files per lookup took 5.5 of the image's 19 s
declare -A MOD_PATHS=()
mod_index() {
  local f n
  while IFS= read -r f; do n=${f##*/}; n=${n%.ko}; MOD_PATHS[${n//-/_}]=$f; done \
    < <(find "$KDIR/lib/modules/$KVER/kernel" -name '*.ko')
}
mod_path() { local n=${1//-/_}; echo "${MOD_PATHS[$n]:-}"; }
mod_deps() { strings "$1" | sed -n 's/^depends=//p' | tr ',' ' '; }
MODS_ORDER=()
mod_add() {
  local name=$1 p d m
  for m in "${MODS_ORDER[@]:-}"; do [ "$m" = "$name" ] && return 0; done
  p=$(mod_path "$name"); [ -n "$p" ] || die "module $name not in $KDIR"
  for d in $(mod_deps "$p"); do mod_add "$d"; done
  MODS_ORDER+=("$name")
}

copy_with_libs() { # dest_root file...: each file at its same absolute path + their ldd closure
  local dst=$1 lib; shift
  local libs=()
  cp -L --parents "$@" "$dst"
  # one ldd for all (one per file took 3.6 s for the interpreter's 65 extension modules)
  for lib in $(ldd "$@" 2>/dev/null | awk '/=>/{print $3} /^[ \t]*\/.*ld-linux/{print $1}' | sort -u); do
    [ -f "$lib" ] && [ ! -e "$dst$lib" ] && libs+=("$lib")
  done
  [ ${#libs[@]} = 0 ] || cp -L --parents "${libs[@]}" "$dst"
  return 0
}

# what decides a tree's copy: names, sizes, times (no hashing of the whole stdlib)
tree_list() { find "$1" \( -name __pycache__ -prune -o -print \) -printf '%p %s %T@\n' 2>/dev/null | sort; }
py_stdlib() { "$1" -c 'import sysconfig; print(sysconfig.get_path("stdlib"))'; }
TREE_EXCLUDES=(--exclude=__pycache__/*.opt-1.pyc --exclude=__pycache__/*.opt-2.pyc --exclude=tests)
copy_tree() { # path dest_root: PATH at its absolute path (symlinks kept), without tests and -O bytecode
  local p; p=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
  [ -e "$p" ] || [ -L "$p" ] || die "--tree: no such file or directory: $1"
  # from its parent: the excludes apply inside the tree, not to the path leading to it
  local parent; parent=$(dirname "$p")
  mkdir -p "$2$parent"
  tar -C "$parent" -cf - "${TREE_EXCLUDES[@]}" "$(basename "$p")" | tar -C "$2$parent" -xf - || die "cannot copy $p"
}
copy_python() { # interpreter dest_root: binary + libraries, trimmed stdlib, its extension modules' libraries
  local given=$1 dst=$2 std f p=$1 t py
  py=$(readlink -f "$given")
  copy_with_libs "$dst" "$py"
  while [ -L "$p" ]; do  # the symlinks from the given name to the binary (a venv's bin/python ...)
    tar -C / -cf - "${p#/}" | tar -C "$dst" -xf - || die "cannot copy $p"
    t=$(readlink "$p"); case $t in /*) p=$t;; *) p=$(dirname "$p")/$t;; esac
  done
  std=$(py_stdlib "$py"); [ -f "$std/os.py" ] || die "--python: no standard library at $std"
  tar -C / -cf - "${TREE_EXCLUDES[@]}" --exclude=test --exclude=site-packages --exclude='config-*' \
      --exclude=idlelib --exclude=tkinter --exclude=turtledemo --exclude=ensurepip --exclude=lib2to3 \
      --exclude=distutils --exclude=pydoc_data --exclude='_test*' --exclude='_ctypes_test*' \
      --exclude='xxlimited*' --exclude='_xxtestfuzz*' --exclude='_tkinter*' "${std#/}" | tar -C "$dst" -xf -
  mkdir -p "$dst$std/site-packages"
  local ext=()
  for f in "$dst$std"/lib-dynload/*.so; do ext+=("${f#"$dst"}"); done
  copy_with_libs "$dst" "${ext[@]}"
  # the interpreter's own ELF files without debug sections (libpython: 23 MB -> 4 MB)
  find "$dst$(dirname "$(dirname "$py")")" -name '*.so*' -type f -exec strip --strip-debug {} + 2>/dev/null || true
  # a wrapper, not a symlink: a venv is found only from the path its python runs under
  printf '#!/bin/sh\nexec %s "$@"\n' "$given" > "$dst/usr/bin/python3"; chmod +x "$dst/usr/bin/python3"
}

cmd_image() {
  local out="$VM_CACHE/initramfs.cpio"
  if [ "${1:-}" = "-o" ]; then out=$2; shift 2; fi
  local py="" trees=()
  while [ $# -gt 0 ]; do
    case $1 in
      --python) py=$2; shift 2;;
      --tree) trees+=("$2"); shift 2;;
      *) break;;
    esac
  done
  cmd_kernel
  local bins=("$@") tools=(candump cansend cangen canbusload ip) b
  local t full
  if [ -n "$py" ]; then
    [ -x "$py" ] || die "--python: not an executable: $py"
    py=$(cd "$(dirname "$py")" && pwd)/$(basename "$py")   # absolute, symlinks kept
    tools+=(bash unshare chrt)   # ./satmd; satmd_tools.bus.lcm_netns / live; SCHED_FIFO
  fi
  for t in "${tools[@]}"; do
    full=$(command -v "$t" || true); [ -n "$full" ] || die "$t not found (apt: can-utils, iproute2)"
    bins+=("$full")
  done
  for b in "${bins[@]}"; do [ -x "$b" ] || die "not an executable: $b"; done
  # inputs that decide whether to rebuild: the binaries, this script, the kernel
  local stamp
  stamp=$( { sha256sum "${bins[@]}" /bin/busybox "$0"; echo "$KVER $VCAN_TXQ $py";
             [ -n "$py" ] && sha256sum "$py" && tree_list "$(py_stdlib "$(readlink -f "$py")")";
             for t in "${trees[@]:-}"; do [ -n "$t" ] && tree_list "$t"; done; } | sha256sum | cut -d' ' -f1)
  if [ -f "$out" ] && [ "$(cat "$out.stamp" 2>/dev/null)" = "$stamp" ]; then
    log "image up to date: $out"; echo "$out"; return 0
  fi
  log "building $out (${#bins[@]} executables)"
  local r; r=$(mktemp -d "$VM_CACHE/rootfs.XXXXXX")
  ROOTFS_TMP=$r
  trap 'rm -rf "${ROOTFS_TMP:-}"' EXIT
  mkdir -p "$r"/{bin,sbin,proc,sys,dev,tmp,share,etc,lib/modules,usr/bin}
  cp /bin/busybox "$r/bin/busybox"
  ln -s /bin/busybox "$r/usr/bin/env"   # for #!/usr/bin/env scripts (./satmd)
  # each at its own absolute path (so rpaths keep working), first on PATH
  local real=()
  for b in "${bins[@]}"; do real+=("$(readlink -f "$b")"); done
  copy_with_libs "$r" "${real[@]}"
  if [ -n "$py" ]; then copy_python "$py" "$r"; fi
  for t in "${trees[@]:-}"; do if [ -n "$t" ]; then copy_tree "$t" "$r"; fi; done
  if [ -n "$py" ]; then  # bytecode for every source without it, named by its path in the guest
    "$py" -m compileall -q -j 0 -s "$r" -p / "$r" >/dev/null 2>&1 || true
  fi
  # modules: CAN + vcan + 9p over virtio-pci, dependencies first
  MODS_ORDER=()
  mod_index
  local m
  for m in can can_raw vcan virtio_pci 9pnet_virtio 9p virtio_net; do mod_add "$m"; done
  : > "$r/etc/modules"
  for m in "${MODS_ORDER[@]}"; do
    cp "$(mod_path "$m")" "$r/lib/modules/"; echo "$(basename "$(mod_path "$m")")" >> "$r/etc/modules"
  done
  cat > "$r/init" <<EOF
#!/bin/busybox sh
/bin/busybox --install -s /bin
export PATH=/usr/local/bin:/usr/bin:/usr/sbin:/sbin:/bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev 2>/dev/null
# (no tmpfs over /tmp: the initramfs is RAM already, and binaries may live under /tmp)
for m in \$(cat /etc/modules); do insmod /lib/modules/\$m || echo "init: insmod \$m failed"; done
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 share /share || echo "init: 9p mount failed"
IP=/usr/bin/ip   # iproute2: busybox sh prefers its own applets over PATH
\$IP link set lo up
# eth0 only with vm.sh run --hostfwd (user-mode network, restrict=on: the host's forwarded
# loopback port is all it reaches); the address the forward connects to
if [ -e /sys/class/net/eth0 ]; then \$IP addr add 10.0.2.15/24 dev eth0 && \$IP link set eth0 up; fi
\$IP link add dev vcan0 type vcan && \$IP link set vcan0 txqueuelen $VCAN_TXQ && \$IP link set vcan0 up \\
  || echo "init: vcan0 setup failed"
script=\$(sed -n 's/.*satmd.script=\([^ ]*\).*/\1/p' /proc/cmdline)
echo "init: kernel \$(uname -r), \$(nproc) cpus, running /share/\$script"
cd /share
sh "/share/\$script"
rc=\$?
echo \$rc > /share/vm.rc
cd /
sync
echo "SATMD_VM_RC=\$rc"
umount /share
poweroff -f
EOF
  chmod +x "$r/init"
  case $out in
    *.gz) (cd "$r" && find . | cpio -o -H newc --quiet | gzip -1) > "$out.tmp";;
    *) (cd "$r" && find . | cpio -o -H newc --quiet) > "$out.tmp";;
  esac
  mv "$out.tmp" "$out"; echo "$stamp" > "$out.stamp"
  # the tree removed in the background (1.2 s) while the VM boots; no stdio: whoever waits
  # for this script's output does not wait for it
  ROOTFS_TMP=
  rm -rf "$r" </dev/null >/dev/null 2>&1 &
  echo "$out"
}

cmd_run() {
  local image="$VM_CACHE/initramfs.cpio" share="" timeout_s=300 smp=1 mem=768 fwd=""
  while [ $# -gt 1 ]; do
    case $1 in
      --image) image=$2; shift 2;; --share) share=$2; shift 2;;
      --timeout) timeout_s=$2; shift 2;; --smp) smp=$2; shift 2;; --mem) mem=$2; shift 2;;
      --hostfwd) fwd=$2; shift 2;;
      *) die "unknown option $1";;
    esac
  done
  local script=${1:-}; [ -f "$script" ] || die "no guest script given (or not a file): '$script'"
  [ -f "$image" ] || die "no image $image (run: vm.sh image BIN...)"
  cmd_kernel
  [ -n "$share" ] || share=$(mktemp -d)
  mkdir -p "$share"; share=$(cd "$share" && pwd)
  rm -f "$share/vm.rc"
  local sname; sname=$(basename "$script")
  [ "$(readlink -f "$script")" = "$share/$sname" ] || cp "$script" "$share/$sname"
  log "booting $KVER (tcg, smp $smp, timeout ${timeout_s}s), share $share"
  local t0=$SECONDS rc=0 net=(-net none)
  if [ -n "$fwd" ]; then
    case $fwd in *[!0-9:]*|:*|*:|*:*:*) die "--hostfwd $fwd: give HOSTPORT:GUESTPORT";; esac
    # restrict=on: isolated guest, only this forward (bound to the host's loopback) is open
    net=(-netdev "user,id=n0,restrict=on,hostfwd=tcp:127.0.0.1:${fwd%%:*}-10.0.2.15:${fwd##*:}"
         -device virtio-net-pci,netdev=n0,romfile=)  # no iPXE option ROM: nothing boots from it
  fi
  timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 \
    -accel tcg,thread=multi -smp "$smp" -m "$mem" -nographic -no-reboot -nodefaults \
    -serial stdio "${net[@]}" \
    -kernel "$KERNEL" -initrd "$image" \
    -append "console=ttyS0 quiet loglevel=4 panic=-1 tsc=reliable clocksource=tsc mitigations=off satmd.script=$sname" \
    -virtfs "local,path=$share,mount_tag=share,security_model=none,id=share" \
    < /dev/null | tee "$share/console.log" || rc=$?
  local wall=$((SECONDS - t0))
  if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then die "VM timed out after ${timeout_s}s (console: $share/console.log)"; fi
  [ -f "$share/vm.rc" ] || die "VM ended without a result (qemu rc $rc, ${wall}s; console: $share/console.log)"
  rc=$(cat "$share/vm.rc")
  log "guest script exit status $rc after ${wall}s"
  return "$rc"
}

case ${1:-} in
  kernel) shift; cmd_kernel; echo "$KERNEL";;
  image) shift; cmd_image "$@";;
  run) shift; cmd_run "$@";;
  *) sed -n '2,/^set -e/p' "$0" | sed 's/^# \{0,1\}//;$d'; exit 2;;
esac
