#!/usr/bin/env bash
# Installs what qahrs needs on a Debian 12 machine and fetches the libfixmath source.
# Safe to run again: it installs only what is missing. Needs root (or sudo) for apt-get.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
# --fetch-only: only obtain the libfixmath source (what CMake calls when it is missing).
fetch_only=0
[ "${1:-}" = "--fetch-only" ] && fetch_only=1

pkgs=(cmake ninja-build gcc make pkg-config gcc-avr avr-libc binutils-avr simavr libsimavr-dev
      libelf-dev libcmocka-dev python3 python3-matplotlib xz-utils)
sudo=""
if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi

missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ] && [ $fetch_only = 0 ]; then
    echo "qahrs: installing ${missing[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# libfixmath source: $LIBFIXMATH_SOURCE_DIR, else .deps/libfixmath (Debian source package,
# falling back to the upstream git repository).
if [ -n "${LIBFIXMATH_SOURCE_DIR:-}" ]; then
    [ -f "$LIBFIXMATH_SOURCE_DIR/libfixmath/fix16.h" ] || {
        echo "qahrs: LIBFIXMATH_SOURCE_DIR=$LIBFIXMATH_SOURCE_DIR has no libfixmath/fix16.h" >&2; exit 1; }
    exit 0
fi
dest="$here/.deps/libfixmath"
[ -f "$dest/libfixmath/fix16.h" ] && exit 0
mkdir -p "$here/.deps"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! grep -rqs '^Types:.*deb-src' /etc/apt/sources.list.d/ && ! grep -qs '^deb-src' /etc/apt/sources.list; then
    if [ -f /etc/apt/sources.list.d/debian.sources ]; then
        echo "qahrs: adding a deb-src entry (copy of debian.sources) to fetch libfixmath's source"
        sed 's/^Types: deb$/Types: deb-src/' /etc/apt/sources.list.d/debian.sources |
            $sudo tee /etc/apt/sources.list.d/qahrs-deb-src.sources >/dev/null
        $sudo apt-get update -qq
    fi
fi
( cd "$tmp" && apt-get source --download-only libfixmath >/dev/null 2>&1 || true )
orig=$(ls "$tmp"/libfixmath_*.orig.tar.* 2>/dev/null | head -n 1 || true)
if [ -n "$orig" ]; then
    mkdir -p "$tmp/src" && tar -xf "$orig" -C "$tmp/src"
    top="$tmp/src"
    [ -f "$top/libfixmath/fix16.h" ] || top=$(dirname "$(dirname "$(find "$tmp/src" -name fix16.h | head -n 1)")")
    rm -rf "$dest" && mv "$top" "$dest"
    echo "qahrs: libfixmath source from Debian ($(basename "$orig")) in $dest"
elif command -v git >/dev/null && git clone --depth 1 https://github.com/PetteriAimonen/libfixmath "$dest" >/dev/null 2>&1; then
    echo "qahrs: libfixmath source from upstream git in $dest"
else
    echo "qahrs: could not obtain libfixmath source; set LIBFIXMATH_SOURCE_DIR" >&2
    exit 1
fi
