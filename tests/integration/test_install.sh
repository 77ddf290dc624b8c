#!/usr/bin/env bash
# The installed software: `cmake --install` of BUILD_DIR into a staging root with the prefix /usr,
# then with another prefix, then the Debian package `cpack -G DEB` builds (unpacked with
# dpkg-deb). Independent truth: the FHS and Debian layout (/usr/bin, /etc, /usr/lib/systemd/system,
# /usr/lib/sysusers.d, /usr/share/doc), systemd-analyze verify on the installed unit, and the
# installed antiswayd checking the installed configuration. Usage: test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
has_line() {  # FILE LINE
  grep -qxF -- "$2" "$1" || fail "$1 has no line: $2"
}

stage=$work/stage
DESTDIR=$stage cmake --install "$build" --prefix /usr >"$work/install.log"
expected="etc/antisway/antiswayd.yaml
usr/bin/antiswayctl
usr/bin/antiswayd
usr/lib/systemd/system/antiswayd.service
usr/lib/sysusers.d/antisway.conf
usr/share/doc/antisway/README.md"
got=$(cd "$stage" && find . -type f | sed 's|^\./||' | sort)
[ "$got" = "$expected" ] || fail "installed files:
$got
expected:
$expected"

unit=$stage/usr/lib/systemd/system/antiswayd.service
has_line "$unit" "ExecStart=/usr/bin/antiswayd --config /etc/antisway/antiswayd.yaml"
has_line "$unit" "Documentation=file:/usr/share/doc/antisway/README.md man:systemd.service(5)"
has_line "$unit" "ReadOnlyPaths=/etc/antisway"
has_line "$stage/usr/lib/sysusers.d/antisway.conf" \
  'u antisway - "antiswayd crane controller" /nonexistent /usr/sbin/nologin'
cmp -s "$src/config/antiswayd.yaml" "$stage/etc/antisway/antiswayd.yaml" ||
  fail "the installed configuration is not config/antiswayd.yaml"

# systemd's own check of the installed unit (verify wants ExecStart's binary to exist, so a copy
# names the staged one; --root would need a whole system under the staging root).
if command -v systemd-analyze >/dev/null; then
  mkdir -p "$work/verify"
  sed "s|=/usr/bin/antiswayd |=$stage/usr/bin/antiswayd |" "$unit" >"$work/verify/antiswayd.service"
  out=$(systemd-analyze verify "$work/verify/antiswayd.service" 2>&1) ||
    fail "systemd-analyze verify: $out"
  [ -z "$out" ] || fail "systemd-analyze verify printed: $out"
fi

# The installed daemon reads the installed configuration.
check=$("$stage/usr/bin/antiswayd" --config "$stage/etc/antisway/antiswayd.yaml" --check-config 2>&1) ||
  fail "antiswayd --check-config on the installed configuration: $check"
grep -q "^scheme: antisway" <<<"$check" || fail "--check-config did not name the scheme: $check"
"$stage/usr/bin/antiswayctl" --help >/dev/null || fail "antiswayctl --help"

# Nothing installed refers to the source or the build tree.
if grep -rlF -e "$src" -e "$build" "$stage" >"$work/refs"; then
  fail "files referring to the source or build tree: $(cat "$work/refs")"
fi

# The installed programs link no simulator code and load nothing from the build tree; the
# operator client needs neither the solver nor the bus drivers.
for bin in antiswayd antiswayctl; do
  symbols=$(nm -C "$stage/usr/bin/$bin" | grep -E 'antisway::(crane_sim|scenario|sim)::' | head -3 || true)
  [ -z "$symbols" ] || fail "installed $bin links simulator code: $symbols"
  libs=$(ldd "$stage/usr/bin/$bin") || fail "ldd $bin: $libs"
  if grep -F -e "$src" -e "$build" -e "not found" <<<"$libs" >"$work/ldd-$bin"; then
    fail "installed $bin loads from the build tree or misses a library: $(cat "$work/ldd-$bin")"
  fi
done
if grep -qE 'libipopt|libgpiod|libyaml-cpp' <<<"$(ldd "$stage/usr/bin/antiswayctl")"; then
  fail "antiswayctl loads the solver, GPIO or YAML library: $(ldd "$stage/usr/bin/antiswayctl")"
fi

# Another prefix: the unit follows it, the configuration goes to PREFIX/etc.
opt=$work/opt
DESTDIR=$opt cmake --install "$build" --prefix /opt/antisway >/dev/null
has_line "$opt/opt/antisway/lib/systemd/system/antiswayd.service" \
  "ExecStart=/opt/antisway/bin/antiswayd --config /opt/antisway/etc/antisway/antiswayd.yaml"
[ -f "$opt/opt/antisway/etc/antisway/antiswayd.yaml" ] || fail "no PREFIX/etc/antisway/antiswayd.yaml"

# The Debian package: the same tree, the configuration a conffile, the service user made by
# systemd-sysusers in postinst, the run-time libraries as dependencies.
(cd "$work" && cpack --config "$build/CPackConfig.cmake" -G DEB -B "$work/deb" >"$work/cpack.log" 2>&1) ||
  fail "cpack: $(tail -20 "$work/cpack.log")"
deb=$(ls "$work"/deb/antisway_*.deb 2>/dev/null | head -1)
if [ -z "$deb" ]; then
  fail "cpack made no .deb"
else
  dpkg-deb -x "$deb" "$work/x"
  got_deb=$(cd "$work/x" && find . -type f | sed 's|^\./||' | sort)
  [ "$got_deb" = "$expected" ] || fail "the package's files:
$got_deb"
  cmp -s "$unit" "$work/x/usr/lib/systemd/system/antiswayd.service" ||
    fail "the package's unit differs from cmake --install's"
  dpkg-deb -e "$deb" "$work/control"
  has_line "$work/control/conffiles" "/etc/antisway/antiswayd.yaml"
  [ -x "$work/control/postinst" ] || fail "postinst is not executable"
  grep -q "systemd-sysusers antisway.conf" "$work/control/postinst" || fail "postinst runs no systemd-sysusers"
  depends=$(dpkg-deb -f "$deb" Depends)
  for lib in libyaml-cpp libspdlog libipopt libsystemd0 systemd; do
    grep -q "$lib" <<<"$depends" || fail "Depends lacks $lib: $depends"
  done
fi

[ "$failures" -eq 0 ] && echo "test_install: installed tree, unit, configuration and package as expected"
exit "$failures"
