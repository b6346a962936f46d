#!/usr/bin/env bash
# Runs a command inside a small qemu guest whose kernel has SocketCAN, with vcan0 and vcan1 up:
# the real-bus tests' way onto a CAN bus on machines whose own kernel has no CAN (see
# ../shared/notes/socketcan.md, and libs/can/CMakeLists.txt for endoservo_add_vcan_test).
#
#   scripts/vcan-guest.sh [--cwd DIR] [--share DIR]... [--timeout S] [--cpus N] [--console] -- CMD [ARG]...
#   scripts/vcan-guest.sh --prepare
#
# The guest boots Debian's own kernel (linux-image-6.1.0-*-amd64, fetched with apt-get download,
# never installed) under qemu with TCG, from a busybox initramfs, and chroots into the host's
# root shared read-only over 9p under a tmpfs overlay: host binaries (candump, cansend, the test
# executables) run unchanged, and writes outside the shares are thrown away with the guest.
# Inside, `ip route add 224.0.0.0/4 dev lo` makes LCM's default multicast URL work.
#
#   --cwd DIR     working directory of CMD in the guest (default: the current one)
#   --share DIR   share DIR read-write at the same path (repeatable; default: the --cwd folder)
#   --show DIR    show DIR read-only at the same path (repeatable): for a folder under /tmp or
#                 /run, which the guest's own tmpfs would hide. The source tree this script
#                 belongs to and ${ENDOSERVO_CONFIG_DIR} are shown always (the tests read
#                 config/ there), so a checkout under /tmp works as one anywhere else.
#   --timeout S   power the guest off after S seconds and exit 124 (default 300)
#   --cpus N      emulated CPUs (default 1), each on its own host thread (multi-threaded TCG):
#                 for a command whose several processes must each keep a period
#   --memory MB   guest memory (default 384): more for a process that locks its memory
#                 (mlockall, as endoservo-servo does) with large libraries mapped
#   --console     copy the guest's serial console (kernel messages) to stderr
#   --prepare     download and build the kernel and initramfs into the cache, then exit; safe
#                 to run concurrently (flock). A normal call prepares lazily when needed.
#
# Exit code: CMD's exit code; 124 on timeout; 125 when the guest itself failed (the console
# log is printed). CMD's stdout and stderr go through the state folder (9p), not the slow serial
# console, and are copied to this script's stdout and stderr when the guest has powered off.
# Cache: ${ENDOSERVO_GUEST_CACHE:-/var/cache/endoservo-guest} (falls back to ~/.cache when that
# is not writable). ENDOSERVO_GUEST_KERNEL_ARGS adds kernel arguments (e.g. "loglevel=7" with
# --console to see why a boot fails). Needs: qemu-system-x86, busybox-static, xz-utils, apt
# (scripts/install-deps.sh).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
support=$here/vcan-guest
default_memory_mb=384  # test executables, a few peer processes, the tmpfs overlay; less boots faster
max_memory_mb=4096
# The guest is a throw-away test machine: quiet, no speculative-execution mitigations (they cost
# about a fifth of the boot under TCG), reboot at once on a panic (qemu then exits).
kernel_args="console=ttyS0 panic=-1 quiet mitigations=off"
default_timeout_s=300
default_cpus=1  # one host thread: most tests are one process and a peer or two
max_cpus=4      # the emulated CPUs beyond the host's cores only contend with each other

die() {
  echo "vcan-guest: $*" >&2
  exit 125
}

cache_dir() {
  local dir=${ENDOSERVO_GUEST_CACHE:-/var/cache/endoservo-guest}
  if mkdir -p "$dir" 2>/dev/null && [ -w "$dir" ]; then
    echo "$dir"
    return
  fi
  [ -z "${ENDOSERVO_GUEST_CACHE:-}" ] || die "cache folder $dir is not writable"
  dir=${XDG_CACHE_HOME:-$HOME/.cache}/endoservo-guest
  mkdir -p "$dir" || die "cannot create the cache folder $dir"
  echo "$dir"
}

# What the cache must have been built from: the kernel package and our initramfs sources.
wanted_stamp() {
  local package=$1
  { echo "$package"; cat "$support/init" "$support/modules" /bin/busybox | sha256sum; } |
    sha256sum | cut -d' ' -f1
}

kernel_package() {
  # The package linux-image-amd64 depends on, e.g. linux-image-6.1.0-58-amd64.
  apt-cache depends linux-image-amd64 2>/dev/null |
    awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }'
}

prepare() {
  local cache
  cache=$(cache_dir)
  exec 9>"$cache/.lock"
  flock 9

  # Without a newer package list we keep what is built: no apt call on the fast path.
  if [ -f "$cache/ready" ] && [ -f "$cache/vmlinux" ] && [ -f "$cache/initramfs.gz" ]; then
    local built_package
    built_package=$(sed -n 1p "$cache/ready")
    if [ "$(sed -n 2p "$cache/ready")" = "$(wanted_stamp "$built_package")" ]; then
      exec 9>&-
      return
    fi
  fi

  for tool in qemu-system-x86_64 busybox xz apt-get dpkg-deb flock gzip; do
    command -v "$tool" >/dev/null || die "$tool is missing (run scripts/install-deps.sh)"
  done
  local package
  package=$(kernel_package)
  if [ -z "$package" ] && [ "$(id -u)" -eq 0 ]; then
    apt-get update -qq >&2 || true
    package=$(kernel_package)
  fi
  [ -n "$package" ] || die "apt knows no linux-image-amd64 (run apt-get update as root)"

  rm -rf "$cache"/build.*  # left by an interrupted run (we hold the lock)
  local work
  work=$(mktemp -d "$cache/build.XXXXXX")
  trap 'rm -rf "$work"' EXIT

  # The kernel and the listed modules, unpacked once per kernel package: a change of init or
  # of the module list then only re-packs the initramfs.
  local kernel_dir=$cache/$package
  local module missing=0
  while read -r module; do
    [ -f "$kernel_dir/modules/$module.ko" ] || missing=1
  done < <(grep -vE '^[[:space:]]*(#|$)' "$support/modules")
  if [ ! -f "$kernel_dir/vmlinux" ] || ((missing)); then
    local deb
    # A .deb already in the cache folder (put there by hand, for an offline machine) is used.
    deb=$(ls "$cache/$package"_*.deb 2>/dev/null | head -1 || true)
    if [ -z "$deb" ]; then
      echo "vcan-guest: downloading $package" >&2
      (cd "$work" && apt-get download -q "$package" >/dev/null 2>&1) ||
        { [ "$(id -u)" -eq 0 ] && apt-get update -qq >&2 &&
          (cd "$work" && apt-get download -q "$package" >&2); } ||
        die "apt-get download $package failed"
      deb=$(ls "$work/$package"_*.deb | head -1)
    fi
    dpkg-deb -x "$deb" "$work/kernel"
    local kernel_version
    kernel_version=$(ls "$work/kernel/lib/modules" | head -1)
    [ -n "$kernel_version" ] || die "$deb has no lib/modules"
    local vmlinuz=$work/kernel/boot/vmlinuz-$kernel_version
    rm -rf "$kernel_dir"
    mkdir -p "$work/unpacked/modules"
    echo "$kernel_version" >"$work/unpacked/version"

    # The uncompressed kernel boots much faster under TCG than decompressing vmlinuz: cut the
    # xz stream out of the bzImage (its offset is that of the xz magic bytes).
    local offset
    offset=$(LC_ALL=C grep -obUaP '\xFD7zXZ\x00' "$vmlinuz" | head -1 | cut -d: -f1)
    [ -n "$offset" ] || die "no xz stream in $vmlinuz"
    xz -dcq --single-stream < <(tail -c +$((offset + 1)) "$vmlinuz") >"$work/unpacked/vmlinux" ||
      die "cannot decompress the kernel in $vmlinuz"
    local file
    while read -r module; do
      file=$(find "$work/kernel/lib/modules/$kernel_version" -name "$module.ko" | head -1)
      [ -n "$file" ] || die "module $module.ko not in $package"
      cp "$file" "$work/unpacked/modules/"
    done < <(grep -vE '^[[:space:]]*(#|$)' "$support/modules")
    mv "$work/unpacked" "$kernel_dir"
  fi

  local root=$work/initramfs
  mkdir -p "$root/bin" "$root/modules"
  cp /bin/busybox "$root/bin/busybox"
  cp "$support/init" "$root/init"
  chmod 755 "$root/init" "$root/bin/busybox"
  grep -vE '^[[:space:]]*(#|$)' "$support/modules" >"$root/modules/order"
  while read -r module; do
    cp "$kernel_dir/modules/$module.ko" "$root/modules/"
  done <"$root/modules/order"
  (cd "$root" && find . | busybox cpio -o -H newc 2>/dev/null | gzip -1) >"$work/initramfs.gz"

  rm -f "$cache/ready"
  cp "$kernel_dir/vmlinux" "$work/vmlinux"
  mv -f "$work/vmlinux" "$cache/vmlinux"
  mv -f "$work/initramfs.gz" "$cache/initramfs.gz"
  printf '%s\n%s\n' "$package" "$(wanted_stamp "$package")" >"$cache/ready"
  rm -rf "$work"
  trap - EXIT
  echo "vcan-guest: guest kernel $(cat "$kernel_dir/version") and initramfs ready in $cache" >&2
  exec 9>&-
}

# --- arguments -------------------------------------------------------------------------------
cwd=$PWD
shares=()
shows=()
timeout_s=$default_timeout_s
cpus=$default_cpus
memory_mb=$default_memory_mb
console=0
do_prepare=0
while (($#)); do
  case "$1" in
    --cwd) cwd=$2; shift 2 ;;
    --share) shares+=("$2"); shift 2 ;;
    --show) shows+=("$2"); shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --memory) memory_mb=$2; shift 2 ;;
    --console) console=1; shift ;;
    --prepare) do_prepare=1; shift ;;
    --help|-h) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    --) shift; break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) break ;;
  esac
done
[[ "$timeout_s" =~ ^[0-9]+$ ]] && ((timeout_s > 0)) || die "--timeout needs a positive number of seconds"
[[ "$cpus" =~ ^[0-9]+$ ]] && ((cpus >= 1 && cpus <= max_cpus)) || die "--cpus needs 1..$max_cpus, not '$cpus'"
[[ "$memory_mb" =~ ^[0-9]+$ ]] && ((memory_mb >= 128 && memory_mb <= max_memory_mb)) ||
  die "--memory needs 128..$max_memory_mb (MB), not '$memory_mb'"

prepare
if ((do_prepare)); then
  (($# == 0)) || die "--prepare takes no command"
  exit 0
fi
(($#)) || die "no command given (see --help)"
# The guest sees the host's files: a command missing here is missing there, so say it now
# rather than after a boot.
command -v "$1" >/dev/null || die "no such command: $1 (not built yet?)"

cache=$(cache_dir)
cwd=$(cd "$cwd" 2>/dev/null && pwd) || die "no such working directory: $cwd"
((${#shares[@]})) || shares=("$cwd")

state=$(mktemp -d "${TMPDIR:-/tmp}/vcan-guest.XXXXXX")
qemu_pid=
cleanup() {
  [ -z "$qemu_pid" ] || kill "$qemu_pid" 2>/dev/null || true
  rm -rf "$state"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# The command as one POSIX shell line for the guest's busybox sh: every word single-quoted.
quote() {
  local q="'\\''"
  printf "'%s'" "${1//\'/$q}"
}
{
  printf 'exec chroot /newroot /usr/bin/env -i -C %s' "$(quote "$cwd")"
  while IFS= read -r -d '' entry; do
    case "$entry" in PWD=*|OLDPWD=*|SHLVL=*|_=*) continue ;; esac
    printf ' %s' "$(quote "$entry")"
  done < <(env -0)
  printf ' %s' "$(quote "PWD=$cwd")"
  for word in "$@"; do printf ' %s' "$(quote "$word")"; done
  printf '\n'
} >"$state/command"

virtfs=(-virtfs "local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap"
        -virtfs "local,path=$state,mount_tag=state,security_model=none,multidevs=remap")
# The guest mounts its own tmpfs on /tmp and /run: a folder there is seen only as a share.
# Folders to be read are shared read-only (the 9p server refuses writes); folders to be written
# read-write. Mounted shortest path first, so a share inside another stacks on it.
hidden_in_guest() {
  case "$1/" in /tmp/*|/run/*) return 0 ;; *) return 1 ;; esac
}
source_tree=$(cd "$here/.." && pwd)
shows+=("$source_tree")
[ -z "${ENDOSERVO_CONFIG_DIR:-}" ] || shows+=("$ENDOSERVO_CONFIG_DIR")
share_list=()
for share in "${shares[@]}"; do
  share=$(cd "$share" 2>/dev/null && pwd) || die "no such folder to share: $share"
  share_list+=("rw $share")
done
for show in "${shows[@]}"; do
  show=$(cd "$show" 2>/dev/null && pwd) || die "no such folder to show: $show"
  hidden_in_guest "$show" || continue
  [[ " ${share_list[*]} " == *" rw $show "* ]] || share_list+=("ro $show")  # written: stays rw
done
: >"$state/mounts"
index=0
while read -r mode share; do
  [ -n "$share" ] || continue
  options="local,path=$share,mount_tag=share$index,security_model=none,multidevs=remap"
  [ "$mode" = rw ] || options+=",readonly=on"
  virtfs+=(-virtfs "$options")
  echo "share$index $share" >>"$state/mounts"
  index=$((index + 1))
done < <(printf '%s\n' "${share_list[@]}" | awk '{ print length($0) "\t" $0 }' | sort -n | cut -f2- | uniq)

accel=tcg
((cpus == 1)) || accel=tcg,thread=multi  # one host thread per emulated CPU
# TCG, not KVM: KVM is present on these machines but does not work with this kernel.
timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 \
  -M pc -accel "$accel" -cpu max -m "${memory_mb}M" -smp "$cpus" \
  -nodefaults -no-reboot -display none -bios /usr/share/qemu/qboot.rom \
  -kernel "$cache/vmlinux" -initrd "$cache/initramfs.gz" \
  -append "$kernel_args ${ENDOSERVO_GUEST_KERNEL_ARGS:-}" \
  -serial "file:$state/console.log" \
  "${virtfs[@]}" </dev/null &
qemu_pid=$!
qemu_rc=0
wait "$qemu_pid" || qemu_rc=$?
qemu_pid=

[ -f "$state/stdout" ] && cat "$state/stdout"
[ -f "$state/stderr" ] && cat "$state/stderr" >&2
if ((console)); then cat "$state/console.log" >&2; fi

if ((qemu_rc == 124 || qemu_rc == 137)); then
  echo "vcan-guest: the guest did not finish within $timeout_s s; its console:" >&2
  cat "$state/console.log" >&2
  exit 124
fi
if [ -f "$state/rc" ]; then
  exit "$(cat "$state/rc")"
fi
echo "vcan-guest: the guest reported no exit code (qemu exited with $qemu_rc)." >&2
[ -f "$state/init-error" ] && echo "vcan-guest: init: $(cat "$state/init-error")" >&2
echo "vcan-guest: guest console:" >&2
cat "$state/console.log" >&2
exit 125
