#!/usr/bin/env bash
# Runs COMMAND with a virtual CAN interface vcan0 up and exits with COMMAND's exit status.
#
# Where the running kernel has vcan, vcan0 is created (or reused) on the host and COMMAND runs
# directly. Otherwise (the build machines' kernels have no CAN at all) COMMAND runs inside a small
# QEMU VM (TCG) booting Debian's own kernel; the VM chroots into the host's root shared over 9p, so
# COMMAND sees the host's files, build tree and can-utils (see "vcan where the kernel has no CAN" in
# the README's "Tests"). The kernel and initramfs are cached, keyed by kernel package version.
#
# Environment:
#   WITH_VCAN_FORCE_VM=1      use the VM even if the host kernel has vcan
#   WITH_VCAN_TIMEOUT_S=N     give up on the VM after N seconds (default 1200)
#   WITH_VCAN_ENV="A B"       extra variables passed into the VM, besides PATH, HOME, USER, LANG,
#                             LC_*, TZ, TERM, TMPDIR, CI, GITHUB_*, CC, CXX, *FLAGS, CMAKE_*, CTEST_*,
#                             GTEST_*, the sanitizers' *_OPTIONS and ANTISWAY_*
#   WITH_VCAN_HOST_TMP=1      let the VM use the host's /tmp instead of a private tmpfs
#   WITH_VCAN_TXQUEUELEN=N    transmit queue length of vcan0 (default 1000)
#   WITH_VCAN_VERBOSE=1       show the VM's boot stages with their times
#   WITH_VCAN_9P_CACHE=MODE   9p cache mode of the host root in the VM (default mmap: reads and writes
#                             go straight to the host, mmap'ed files, e.g. programs, are cached and
#                             MAP_SHARED works; loose caches all but misses host-side changes)
#   WITH_VCAN_MEM_MB=N        VM memory (default 1024)
#   WITH_VCAN_CACHE=DIR       cache directory (default ${XDG_CACHE_HOME:-$HOME/.cache}/antisway-vcan)
#   WITH_VCAN_GPIO_SIM=1      also provide the kernel's GPIO simulator (gpio-sim, configfs mounted on
#                             /sys/kernel/config): on the host where its kernel has it (modprobe),
#                             else in the VM, with gpio-sim built for the VM's kernel by
#                             tools/vcan/gpio-sim-build.sh (once, cached beside the kernel);
#                             COMMAND then sees ANTISWAY_WITH_GPIO_SIM=1
# In the VM, COMMAND's stdout and stderr both reach this script's stdout (the VM's serial console),
# its stdin is /dev/null, and it runs as root in a chroot of the host's /; /tmp is a private tmpfs
# unless the working directory is under /tmp.
# COMMAND always sees ANTISWAY_WITH_VCAN=1 (tests use it to tell "no vcan0" apart from "not run
# through this script").
set -euo pipefail

script_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
readonly script_dir
readonly init_script=$script_dir/vcan/init
readonly timeout_s=${WITH_VCAN_TIMEOUT_S:-1200}
readonly txqueuelen=${WITH_VCAN_TXQUEUELEN:-1000}
readonly cache_root=${WITH_VCAN_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/antisway-vcan}
# Modules the VM needs; their dependencies are found from each module's own .modinfo.
readonly wanted_modules=(virtio_pci 9pnet_virtio 9p can_raw can_bcm vcan)
readonly gpio_sim=${WITH_VCAN_GPIO_SIM:-0}

log() { echo "with-vcan: $*" >&2; }
die() {
  log "error: $*"
  exit 125
}

if [ $# -eq 0 ]; then
  echo "usage: $0 COMMAND [ARGS...]   (runs COMMAND with vcan0 up, exits with its status)" >&2
  exit 2
fi

# Scratch directories of this run, removed however it ends.
temp_dirs=()
trap '[ ${#temp_dirs[@]} -eq 0 ] || rm -rf "${temp_dirs[@]}"' EXIT
# Sets $scratch to a new scratch directory named after $1 (not in a subshell: it must be recorded).
scratch_dir() {
  scratch=$(mktemp -d "$cache_root/$1.XXXXXX")
  temp_dirs+=("$scratch")
}

as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo -n)

# --- direct path: the host kernel has vcan -----------------------------------------------------

host_vcan_up() {
  [ "${WITH_VCAN_FORCE_VM:-0}" != 1 ] || return 1
  command -v ip >/dev/null || return 1
  if ! ip -d link show dev vcan0 2>/dev/null | grep -qw vcan; then
    "${as_root[@]}" modprobe vcan 2>/dev/null || true
    "${as_root[@]}" ip link add dev vcan0 type vcan 2>/dev/null || return 1
    "${as_root[@]}" ip link set vcan0 txqueuelen "$txqueuelen" || return 1
  fi
  ip link show dev vcan0 | grep -q '[<,]UP[,>]' || "${as_root[@]}" ip link set vcan0 up || return 1
}

# gpio-sim on the host, when asked for: the module and configfs mounted.
host_gpio_sim_up() {
  [ "$gpio_sim" = 1 ] || return 0
  [ -d /sys/kernel/config/gpio-sim ] && return 0
  "${as_root[@]}" modprobe gpio-sim 2>/dev/null || return 1
  mountpoint -q /sys/kernel/config ||
    "${as_root[@]}" mount -t configfs none /sys/kernel/config 2>/dev/null || return 1
  [ -d /sys/kernel/config/gpio-sim ]
}

if host_vcan_up && host_gpio_sim_up; then
  export ANTISWAY_WITH_VCAN=1
  [ "$gpio_sim" != 1 ] || export ANTISWAY_WITH_GPIO_SIM=1
  status=0
  "$@" || status=$?
  exit "$status"
fi

# --- VM path -------------------------------------------------------------------------------------

ensure_packages() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${as_root[@]}" apt-get update -qq
  "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
}

# Prints "<package> <version>" of the versioned kernel package that linux-image-amd64 depends on
# (one apt-cache call: the meta package pins it as "Depends: linux-image-X-amd64 (= VERSION)").
kernel_package() {
  apt-cache show --no-all-versions linux-image-amd64 2>/dev/null |
    sed -n 's/^Depends:.*\(linux-image-[^ ,]*-amd64\) (= \([^)]*\)).*/\1 \2/p' | head -n 1 | grep .
}

# Module file (relative to the modules dir) named $1, where - and _ are the same.
module_file() {
  local pattern=${1//[-_]/[-_]}
  find "$modules_dir/kernel" -regex ".*/${pattern}\.ko\(\.xz\|\.zst\|\.gz\)?" -print -quit
}

# Appends module $1 and (first) its dependencies to load_order, decompressed into $2.
resolve_module() {
  local name=${1//-/_} out=$2 file dep deps
  case " ${load_order[*]:-} " in *" $name "*) return 0 ;; esac
  if grep -Eq "/${name//_/[-_]}\.ko$" "$modules_dir/modules.builtin" 2>/dev/null; then
    return 0
  fi
  file=$(module_file "$name")
  [ -n "$file" ] || die "kernel module $name not found in ${modules_dir}"
  case "$file" in
    *.ko.xz) xz -dc "$file" >"$out/$name.ko" ;;
    *.ko.zst) zstd -qdc "$file" >"$out/$name.ko" || die "zstd is needed to unpack $file" ;;
    *.ko.gz) gzip -dc "$file" >"$out/$name.ko" ;;
    *) cp "$file" "$out/$name.ko" ;;
  esac
  deps=$(tr '\0' '\n' <"$out/$name.ko" | sed -n 's/^depends=//p' | head -n 1)
  for dep in ${deps//,/ }; do resolve_module "$dep" "$out"; done
  load_order+=("$name")
}

# Downloads and unpacks the kernel package into $kernel_dir (vmlinuz + modules/ + load-order).
prepare_kernel() {
  local pkg=$1 version=$2 work
  scratch_dir unpack
  work=$scratch
  log "downloading $pkg $version (one-off, cached in $kernel_dir)"
  local sandbox=()
  # As root apt drops to _apt, which cannot write into a private directory: stay root for this.
  [ "$(id -u)" -ne 0 ] || sandbox=(-o APT::Sandbox::User=root)
  (cd "$work" && apt-get download -q "${sandbox[@]}" "$pkg=$version" >&2) ||
    die "apt-get download $pkg=$version failed"
  dpkg -x "$work"/*.deb "$work/root"
  local vmlinuz
  vmlinuz=$(ls "$work"/root/boot/vmlinuz-* | head -n 1)
  [ -f "$vmlinuz" ] || die "no boot/vmlinuz-* in $pkg"
  modules_dir=$(ls -d "$work"/root/lib/modules/* 2>/dev/null | head -n 1)
  [ -d "$modules_dir" ] || modules_dir=$(ls -d "$work"/root/usr/lib/modules/* | head -n 1)
  [ -d "$modules_dir" ] || die "no lib/modules/<version> in $pkg"
  mkdir -p "$work/out/modules"
  load_order=()
  local m
  for m in "${wanted_modules[@]}"; do resolve_module "$m" "$work/out/modules"; done
  printf '%s\n' "${load_order[@]}" >"$work/out/modules/load-order"
  cp "$vmlinuz" "$work/out/vmlinuz"
  rm -rf "$kernel_dir"
  mv "$work/out" "$kernel_dir"
  rm -rf "$work"
}

# Builds the initramfs for $kernel_dir and the current init script into $1 (with the modules of
# directory $2 under lib/modules/gpio-sim when given).
build_initramfs() {
  local out=$1 extra=${2:-} stage
  scratch_dir initramfs
  stage=$scratch
  mkdir -p "$stage"/{bin,sbin,usr/bin,usr/sbin,lib/modules,proc,sys,dev,host}
  cp /bin/busybox "$stage/bin/busybox"
  cp "$init_script" "$stage/init"
  chmod 755 "$stage/init"
  cp "$kernel_dir"/modules/* "$stage/lib/modules/"
  if [ -n "$extra" ]; then
    mkdir -p "$stage/lib/modules/gpio-sim"
    cp "$extra"/* "$stage/lib/modules/gpio-sim/"
  fi
  (cd "$stage" && find . -print0 | cpio --null -o -H newc -R 0:0 --quiet) | gzip -6 >"$out.tmp"
  mv "$out.tmp" "$out"
  rm -rf "$stage"
}

ensure_packages qemu-system-x86 busybox-static cpio
[ -f "$init_script" ] || die "missing $init_script"
mkdir -p "$cache_root"

exec 9>"$cache_root/lock"
flock 9 # one builder at a time; runs share the finished files
if ! read -r kernel_pkg kernel_version < <(kernel_package); then
  # Offline or no apt lists: a kernel cached earlier will do; otherwise refresh the lists.
  cached=$(ls -d "$cache_root"/linux-image-*/vmlinuz 2>/dev/null | tail -n 1 || true)
  if [ -n "$cached" ]; then
    kernel_pkg=cached kernel_version=$(dirname "$cached")
  else
    "${as_root[@]}" apt-get update -qq
    read -r kernel_pkg kernel_version < <(kernel_package) ||
      die "cannot find the kernel package linux-image-amd64 depends on"
  fi
fi
if [ "$kernel_pkg" = cached ]; then
  kernel_dir=$kernel_version
else
  kernel_dir=$cache_root/${kernel_pkg}_$kernel_version
fi
[ -f "$kernel_dir/vmlinuz" ] || prepare_kernel "$kernel_pkg" "$kernel_version"
# gpio-sim, when asked for: built once for this kernel (package and version from the cache's name).
gpio_dir='' initramfs_kind='initramfs'
if [ "$gpio_sim" = 1 ]; then
  gpio_dir=$kernel_dir/gpio-sim
  if [ ! -f "$gpio_dir/load-order" ]; then
    kernel_name=${kernel_dir##*/}
    log "building gpio-sim for ${kernel_name} (one-off, cached in $gpio_dir)"
    "$script_dir/vcan/gpio-sim-build.sh" "${kernel_name%%_*}" "${kernel_name#*_}" "$gpio_dir" ||
      die "gpio-sim for ${kernel_name} could not be built (WITH_VCAN_GPIO_SIM=1)"
  fi
  initramfs_kind='initramfs-gpio-sim'
fi
initramfs_key=$(cat "$init_script" "$kernel_dir/modules/load-order" /bin/busybox \
  ${gpio_dir:+"$gpio_dir"/*} | sha256sum | cut -c1-16)
initramfs=$kernel_dir/$initramfs_kind-$initramfs_key.cpio.gz
[ -f "$initramfs" ] || build_initramfs "$initramfs" "$gpio_dir"
# Those built from older init scripts; the other kind (with or without gpio-sim) stays.
for old in "$kernel_dir/$initramfs_kind"-????????????????.cpio.gz; do
  [ "$old" = "$initramfs" ] || rm -f "$old"
done
flock -u 9
exec 9>&-

# The command runs in the VM as a script; values are single-quoted, so any byte survives.
quote() { printf "'%s'" "${1//\'/\'\\\'\'}"; }
scratch_dir run
run_dir=$scratch
case "$run_dir" in *[[:space:]]*) die "cache path must not contain spaces: $run_dir" ;; esac
cwd=$(pwd)
use_tmpfs=1
case "$cwd/" in /tmp/*) use_tmpfs=0 ;; esac # a tmpfs would hide the working directory
[ "${WITH_VCAN_HOST_TMP:-0}" != 1 ] || use_tmpfs=0

env_args=(ANTISWAY_WITH_VCAN=1)
[ "$gpio_sim" != 1 ] || env_args+=(ANTISWAY_WITH_GPIO_SIM=1)
for var in $(compgen -e); do
  case "$var" in
    PATH | HOME | USER | LOGNAME | SHELL | LANG | LANGUAGE | LC_* | TZ | TERM | TMPDIR | CI | \
      CC | CXX | CFLAGS | CXXFLAGS | LDFLAGS | MAKEFLAGS | CMAKE_* | CTEST_* | GTEST_* | \
      ASAN_OPTIONS | UBSAN_OPTIONS | TSAN_OPTIONS | LSAN_OPTIONS | ANTISWAY_* | GITHUB_*) ;;
    *) case " ${WITH_VCAN_ENV:-} " in *" $var "*) ;; *) continue ;; esac ;;
  esac
  case "$var" in ANTISWAY_WITH_VCAN | ANTISWAY_WITH_GPIO_SIM) continue ;; esac
  env_args+=("$var=${!var}")
done
{
  echo "cd -- $(quote "$cwd") || { echo 'with-vcan: cannot enter the working directory in the VM'; exit 125; }"
  [ -z "${TMPDIR:-}" ] || echo "mkdir -p -- $(quote "$TMPDIR")"
  printf 'exec /usr/bin/env -i'
  for a in "${env_args[@]}"; do printf ' %s' "$(quote "$a")"; done
  for a in "$@"; do printf ' %s' "$(quote "$a")"; done
  echo
} >"$run_dir/run.sh"

marker=$(od -An -N8 -tx1 /dev/urandom | tr -d ' \n')
log "no vcan in this kernel: running in a QEMU VM (${kernel_dir##*/}, TCG)"
started_ns=$(date +%s%N)
qemu_status=0
timeout -k 10 "$timeout_s" qemu-system-x86_64 \
  -accel tcg -cpu max -m "${WITH_VCAN_MEM_MB:-1024}" -smp 2 -no-reboot -nic none \
  -display none -vga none -serial stdio -monitor none \
  -kernel "$kernel_dir/vmlinuz" -initrd "$initramfs" \
  -append "console=ttyS0 quiet loglevel=1 panic=-1 with_vcan_run=$run_dir with_vcan_marker=$marker with_vcan_tmpfs=$use_tmpfs with_vcan_txqueuelen=$txqueuelen with_vcan_verbose=${WITH_VCAN_VERBOSE:-0} with_vcan_9p_cache=${WITH_VCAN_9P_CACHE:-mmap} with_vcan_gpio_sim=$gpio_sim" \
  -virtfs local,path=/,mount_tag=hostroot,security_model=none,multidevs=remap \
  </dev/null | tee "$run_dir/console.log" |
  sed -u -e "/^WITH-VCAN-$marker /d" -e '/reboot: Power down/d' || qemu_status=$?
elapsed_ms=$((($(date +%s%N) - started_ns) / 1000000))
elapsed=$((elapsed_ms / 1000)).$(printf '%03d' $((elapsed_ms % 1000)))

result=$(tr -d '\r' <"$run_dir/console.log" | grep -a -o "WITH-VCAN-$marker .*" | tail -n 1 || true)
case "$result" in
  "WITH-VCAN-$marker status "*)
    status=${result##* }
    log "VM finished in ${elapsed} s, command exit status $status"
    exit "$status"
    ;;
  "WITH-VCAN-$marker setup-failed "*)
    die "VM setup failed: ${result#* setup-failed }"
    ;;
  *)
    if [ "$qemu_status" -eq 124 ] || [ "$qemu_status" -eq 137 ]; then
      die "VM timed out after $timeout_s s (WITH_VCAN_TIMEOUT_S) without reporting the command's status"
    fi
    die "VM ended (qemu status $qemu_status) without reporting the command's status"
    ;;
esac
