#!/usr/bin/env bash
# Builds the Debian package and installs it in a clean Debian 12 root, then runs
# the installed `lobe --help`, `lobe info @default` and `lobe-studio --help` there.
#
#   packaging/test-deb.sh [BUILD_DIR] [ROOT]     (defaults: build, /var/tmp/lobe-cleanroot)
#
# The root is a `debootstrap --variant=minbase bookworm` tree (made once, reused
# as a pristine copy); apt inside it resolves the package's dependencies from
# Debian's archive. Needs root, debootstrap and network access to the archive.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
root="${2:-/var/tmp/lobe-cleanroot}"
mirror="${LOBE_DEBIAN_MIRROR:-http://deb.debian.org/debian}"

(cd "$build" && cpack -G DEB >/dev/null)
deb="$(ls -t "$build"/lobe-studio_*.deb | head -n 1)"
echo "test-deb: built $deb ($(du -h "$deb" | cut -f1))"
dpkg-deb --field "$deb" Depends | tr ',' '\n' | sed 's/^ */  depends: /'

pristine="$root.pristine"
if [ ! -d "$pristine" ]; then
  debootstrap --variant=minbase bookworm "$pristine" "$mirror" >/dev/null
fi
rm -rf "$root"
cp -a "$pristine" "$root"
cleanup() {
  for m in dev/pts dev proc; do umount "$root/$m" 2>/dev/null || true; done
}
trap cleanup EXIT
mount -t proc proc "$root/proc"
mount --bind /dev "$root/dev"
mount --bind /dev/pts "$root/dev/pts"
cp /etc/resolv.conf "$root/etc/resolv.conf"
cp "$deb" "$root/tmp/"
name="$(basename "$deb")"
chroot "$root" /usr/bin/env DEBIAN_FRONTEND=noninteractive apt-get update -qq
chroot "$root" /usr/bin/env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y -qq --no-install-recommends "/tmp/$name" >/dev/null
echo "test-deb: installed in $root"
chroot "$root" lobe --help | head -n 3
chroot "$root" lobe info @default
chroot "$root" /usr/bin/env QT_QPA_PLATFORM=offscreen lobe-studio --help | head -n 3
test -f "$root/usr/share/applications/org.lobestudio.LobeStudio.desktop"
test -f "$root/usr/share/metainfo/org.lobestudio.LobeStudio.metainfo.xml"
test -f "$root/usr/share/icons/hicolor/scalable/apps/org.lobestudio.LobeStudio.svg"
echo "test-deb: OK"
