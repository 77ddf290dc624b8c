#!/usr/bin/env bash
# Builds the kernel's GPIO simulator (gpio-sim) for the with-vcan VM's kernel, out of tree, and puts
# it with the modules it needs into OUT_DIR: *.ko and load-order (one module name a line, the
# dependencies first). Called by tools/with-vcan.sh when WITH_VCAN_GPIO_SIM=1; the result is cached
# there beside the kernel, keyed by the kernel package's version.
#
#   tools/vcan/gpio-sim-build.sh KERNEL_PACKAGE VERSION OUT_DIR
#   e.g. tools/vcan/gpio-sim-build.sh linux-image-6.1.0-59-amd64 6.1.195-1 ~/.cache/...
#
# Debian's kernel (bookworm: CONFIG_GPIO_SIM is not set) has gpiolib with its character device and
# configfs (a module), which gpio-sim needs. The pieces, all from Debian's archive at VERSION, the
# same version as the kernel (their mismatch is an error, not a warning):
#   KERNEL_PACKAGE             its /boot/config-* (what to build) and its configfs module
#   linux-headers-RELEASE      the kbuild tree (and linux-headers-ABI-common, linux-kbuild-SERIES)
#   linux-source-SERIES        drivers/gpio/gpio-sim.c, drivers/gpio/gpiolib.h, kernel/irq/irq_sim.c
# irq_sim.c (CONFIG_IRQ_SIM, a bool that only gpio-sim and gpio-mockup select) is compiled into the
# module when the kernel lacks it, with one line changed: it calls the unexported irq_to_desc(), which
# generic_handle_irq() does for it. The compiler is the one named in the kernel's configuration
# (CONFIG_CC_VERSION_TEXT, e.g. gcc-12), installed with apt-get where it is missing.
set -euo pipefail

log() { echo "gpio-sim-build: $*" >&2; }
die() {
  log "error: $*"
  exit 1
}

[ $# -eq 3 ] || die "usage: $0 KERNEL_PACKAGE VERSION OUT_DIR"
readonly pkg=$1 version=$2 out_dir=$3
release=${pkg#linux-image-}        # 6.1.0-59-amd64
abi=${release%-*}                  # 6.1.0-59
upstream=${version%%-*}            # 6.1.195
upstream=${upstream%%+*}
series=$(echo "$upstream" | cut -d. -f1-2) # 6.1
[ "$release" != "$pkg" ] && [ -n "$abi" ] && [ -n "$series" ] ||
  die "cannot tell the kernel release from package '$pkg' version '$version'"

as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo -n)
started_s=$(date +%s)
mkdir -p "$(dirname "$out_dir")"
work=$(mktemp -d "$(dirname "$out_dir")/gpio-sim-build.XXXXXX")
trap 'rm -rf "$work"' EXIT

# --- the packages, all at the kernel's version -----------------------------------------------------
pkgs=("$pkg" "linux-headers-$release" "linux-headers-$abi-common" "linux-kbuild-$series"
  "linux-source-$series")
sandbox=()
# As root apt drops to _apt, which cannot write into a private directory: stay root for this.
[ "$(id -u)" -ne 0 ] || sandbox=(-o APT::Sandbox::User=root)
for p in "${pkgs[@]}"; do
  if ! (cd "$work" && apt-get download -q "${sandbox[@]}" "$p=$version" >"$work/download.log" 2>&1); then
    have=$(apt-cache madison "$p" 2>/dev/null | awk -F'|' '{gsub(/ /, "", $2); print $2}' | paste -sd' ')
    die "$p $version (to match the VM's kernel $pkg $version) is not in the apt archive" \
      "(it has: ${have:-none}); run apt-get update, or clear the VM's kernel cache so that" \
      "with-vcan.sh takes the kernel the archive now carries"
  fi
done
log "downloaded ${pkgs[*]} ($version, $(du -sm "$work" | cut -f1) MB) in $(($(date +%s) - started_s)) s"
for deb in "$work"/*.deb; do dpkg -x "$deb" "$work/root"; done
log "unpacked in $(($(date +%s) - started_s)) s"

config=$(ls "$work"/root/boot/config-* 2>/dev/null | head -n 1 || true)
[ -f "$config" ] || die "no boot/config-* in $pkg"
modules_dir=$(ls -d "$work"/root/lib/modules/* "$work"/root/usr/lib/modules/* 2>/dev/null | head -n 1 || true)
[ -d "$modules_dir" ] || die "no lib/modules/<release> in $pkg"
option() { sed -n "s/^CONFIG_$1=//p" "$config"; }
[ "$(option GPIOLIB)" = y ] || die "the kernel $release has no gpiolib (CONFIG_GPIOLIB)"
[ "$(option GPIO_CDEV)" = y ] || die "the kernel $release has no GPIO character device (CONFIG_GPIO_CDEV)"
case "$(option CONFIGFS_FS)" in y | m) ;; *) die "the kernel $release has no configfs (CONFIG_CONFIGFS_FS)" ;; esac

mkdir -p "$work/out"
load_order=()
# Module file of the kernel package named $1, where - and _ are the same.
module_file() {
  find "$modules_dir/kernel" -regex ".*/${1//[-_]/[-_]}\.ko\(\.xz\|\.zst\|\.gz\)?" -print -quit
}
# Copies module $1 (its dependencies first) from the kernel package into out/, decompressed.
add_module() {
  local name=${1//-/_} file dep
  case " ${load_order[*]:-} " in *" $name "*) return 0 ;; esac
  grep -Eq "/${name//_/[-_]}\.ko$" "$modules_dir/modules.builtin" 2>/dev/null && return 0
  if [ ! -f "$work/out/$name.ko" ]; then
    file=$(module_file "$name")
    [ -n "$file" ] || die "kernel module $name not found in $pkg"
    case "$file" in
      *.ko.xz) xz -dc "$file" >"$work/out/$name.ko" ;;
      *.ko.zst) zstd -qdc "$file" >"$work/out/$name.ko" ;;
      *.ko.gz) gzip -dc "$file" >"$work/out/$name.ko" ;;
      *) cp "$file" "$work/out/$name.ko" ;;
    esac
  fi
  for dep in $(modinfo_field "$work/out/$name.ko" depends | tr , ' '); do add_module "$dep"; done
  load_order+=("$name")
}
modinfo_field() { tr '\0' '\n' <"$1" | sed -n "s/^$2=//p" | head -n 1; }

add_module configfs # gpio-sim's devices are made through it
case "$(option GPIO_SIM)" in
  y)
    log "the kernel $release has gpio-sim built in: nothing to build"
    ;;
  m)
    log "the kernel $release ships gpio-sim as a module: using it"
    add_module gpio_sim
    ;;
  *)
    # --- build it out of tree --------------------------------------------------------------------
    headers=$work/root/usr/src/linux-headers-$release
    [ -f "$headers/Makefile" ] || die "no usr/src/linux-headers-$release in linux-headers-$release"
    # The flavour's Makefile includes the common tree by its installed path: point it here.
    sed -i "s|^include /usr/src/|include $work/root/usr/src/|" "$headers/Makefile"
    tarball=$work/root/usr/src/linux-source-$series.tar.xz
    [ -f "$tarball" ] || die "no usr/src/linux-source-$series.tar.xz in linux-source-$series"
    top=linux-source-$series
    tar -xJf "$tarball" -C "$work" "$top/Makefile" "$top/drivers/gpio/gpio-sim.c" \
      "$top/drivers/gpio/gpiolib.h" "$top/kernel/irq/irq_sim.c" ||
      die "gpio-sim's sources are missing from linux-source-$series"
    src_version=$(sed -n 's/^\(VERSION\|PATCHLEVEL\|SUBLEVEL\) = //p' "$work/$top/Makefile" | paste -sd.)
    [ "$src_version" = "$upstream" ] ||
      die "linux-source-$series $version holds kernel $src_version, not $upstream as $pkg $version"
    mod=$work/mod
    mkdir -p "$mod"
    cp "$work/$top/drivers/gpio/gpio-sim.c" "$mod/gpio-sim-main.c"
    cp "$work/$top/drivers/gpio/gpiolib.h" "$mod/"
    objs=gpio-sim-main.o
    if [ "$(option IRQ_SIM)" != y ]; then
      cp "$work/$top/kernel/irq/irq_sim.c" "$mod/"
      sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' "$mod/irq_sim.c"
      grep -q 'generic_handle_irq(irqnum);' "$mod/irq_sim.c" ||
        die "kernel/irq/irq_sim.c of $src_version no longer has the line to change (irq_to_desc)"
      objs="$objs irq_sim.o"
    fi
    printf 'obj-m := gpio-sim.o\ngpio-sim-y := %s\n' "$objs" >"$mod/Kbuild"
    # The kernel's compiler (its major version: Debian builds with gcc-N and checks only that).
    cc_text=$(option CC_VERSION_TEXT | tr -d '"')
    cc=$(echo "$cc_text" | awk '{print $1}')
    case "$cc" in gcc-[0-9]*) ;; *) die "the kernel was built with '$cc_text': only gcc-N is handled" ;; esac
    if ! command -v "$cc" >/dev/null || ! command -v make >/dev/null; then
      log "installing $cc and make (the kernel was built with $cc_text)"
      export DEBIAN_FRONTEND=noninteractive
      "${as_root[@]}" apt-get install -y -qq --no-install-recommends "$cc" make libelf1 >&2 ||
        die "cannot install $cc"
    fi
    host_cc=$("$cc" --version | head -n 1)
    [ "$host_cc" = "$cc_text" ] || log "note: the kernel was built with '$cc_text', building with '$host_cc'"
    if ! nice make -s -C "$headers" M="$mod" modules >"$work/make.log" 2>&1; then
      cat "$work/make.log" >&2
      die "building gpio-sim against linux-headers-$release failed"
    fi
    # Debian's own modules come without their debug sections: so does this one (0.7 -> 0.1 MB).
    strip --strip-debug -o "$work/out/gpio_sim.ko" "$mod/gpio-sim.ko"
    add_module gpio_sim
    # The module must carry the kernel's own vermagic (release, SMP, preempt, modversions).
    ours=$(modinfo_field "$work/out/gpio_sim.ko" vermagic)
    theirs=$(modinfo_field "$work/out/configfs.ko" vermagic)
    [ -n "$ours" ] && [ "$ours" = "$theirs" ] ||
      die "gpio-sim's vermagic '$ours' differs from the kernel's modules' '$theirs'"
    ;;
esac

printf '%s\n' "${load_order[@]}" >"$work/out/load-order"
rm -rf "$out_dir"
mv "$work/out" "$out_dir"
log "gpio-sim for $release ($version) ready in $out_dir: ${load_order[*]} ($(($(date +%s) - started_s)) s)"
