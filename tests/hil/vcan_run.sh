#!/bin/bash
# Runs a command with virtual CAN interfaces up, and exits with its exit code.
#
#   vcan_run.sh [--ifaces vcan0,vcan1] [--timeout S] [--cache DIR] [--native|--guest] -- CMD ARGS...
#
# Native when this kernel has vcan (the interfaces exist, or as root
# `modprobe vcan` and `ip link add dev X type vcan` succeed; interfaces it
# creates are left up for the next run). Otherwise in a QEMU guest under TCG
# (software emulation; ../shared/DESIGN.md): Debian's kernel, which has CAN as
# modules, an initramfs of busybox-static and the modules vcan and 9p need, the
# host's / shared over 9p and chrooted into, so CMD runs as root on the host's
# own binaries and files, in the caller's working directory. The guest writes
# CMD's output (stdout and stderr) to a file on the shared file system, which is
# streamed to our stdout; the console's kernel messages stay in console.log
# and are shown only when the guest fails.
#
# CMD sees OSFTDE_VCAN=<the interface list>, PATH, HOME, LANG/LC_ALL/TZ/TERM,
# TMPDIR, every OSFTDE_* variable and the sanitizers' *SAN_OPTIONS.
# Exit code: CMD's; 124 if the time ran out (the guest is killed); 125 if the
# environment is missing something (said on stderr) or the guest failed; 2 on
# bad usage. Never a silent skip.
#
# Environment: OSFTDE_VCAN_MODE=auto|native|guest (as --native/--guest);
# OSFTDE_VCAN_KERNEL=<version> (default: the newest /boot/vmlinuz-* whose
# modules have vcan); OSFTDE_VCAN_GUEST_MEM=<MiB> (2048; ASan, UBSan and LSan
# binaries ran at 512 too); OSFTDE_VCAN_GUEST_CPUS=<n> (2);
# OSFTDE_VCAN_9P_CACHE=loose|none|mmap (loose, see below); OSFTDE_VCAN_CACHE=<dir>
# (as --cache: where the initramfs is kept; it is rebuilt when the kernel, its
# module list or the guest's init below change).
set -u

usage() {
  sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
say() { echo "vcan_run: $*" >&2; }
die() {
  say "$*"
  exit 125
}

ifaces=vcan0
timeout_s=600
cache=${OSFTDE_VCAN_CACHE:-${TMPDIR:-/tmp}/osftde-vcan-guest-$(id -u)}
mode=${OSFTDE_VCAN_MODE:-auto}
while [ $# -gt 0 ]; do
  case "$1" in
    --ifaces) ifaces=${2:?}; shift 2 ;;
    --timeout) timeout_s=${2:?}; shift 2 ;;
    --cache) cache=${2:?}; shift 2 ;;
    --native) mode=native; shift ;;
    --guest) mode=guest; shift ;;
    -h|--help) usage ;;
    --) shift; break ;;
    *) say "unknown option $1"; usage ;;
  esac
done
[ $# -gt 0 ] || { say "no command given"; usage; }
case "$timeout_s" in ''|*[!0-9]*) say "--timeout takes whole seconds"; usage ;; esac
case "$mode" in auto|native|guest) ;; *) say "OSFTDE_VCAN_MODE must be auto, native or guest"; usage ;; esac
IFS=, read -r -a iface_list <<<"$ifaces"
[ ${#iface_list[@]} -gt 0 ] || { say "--ifaces is empty"; usage; }
for i in "${iface_list[@]}"; do
  [[ "$i" =~ ^[A-Za-z0-9_.-]{1,15}$ ]] || { say "bad interface name '$i'"; usage; }
done
export OSFTDE_VCAN="$ifaces"

# --- native -----------------------------------------------------------------

native_reason=""
native_ready() {
  local i missing=()
  for i in "${iface_list[@]}"; do
    if [ -e "/sys/class/net/$i" ]; then
      # 280 = ARPHRD_CAN
      [ "$(cat "/sys/class/net/$i/type")" = 280 ] || die "$i exists but is not a CAN interface"
      if ! ip link show dev "$i" 2>/dev/null | grep -q '[<,]UP[,>]'; then
        ip link set dev "$i" up 2>/dev/null || { native_reason="$i is down and 'ip link set $i up' failed"; return 1; }
      fi
    else
      missing+=("$i")
    fi
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" != 0 ]; then
    native_reason="${missing[*]} missing and not root (cannot modprobe vcan / ip link add)"
    return 1
  fi
  if [ ! -d /sys/module/vcan ] && ! modprobe vcan 2>/dev/null; then
    native_reason="no vcan in this kernel ($(uname -r): modprobe vcan failed)"
    return 1
  fi
  for i in "${missing[@]}"; do
    if ! ip link add dev "$i" type vcan 2>/dev/null || ! ip link set dev "$i" up; then
      native_reason="no vcan in this kernel ($(uname -r): ip link add dev $i type vcan failed)"
      return 1
    fi
  done
  return 0
}

if [ "$mode" != guest ]; then
  if native_ready; then
    timeout -k 5 "$timeout_s" "$@"
    rc=$?
    [ $rc -eq 124 ] && say "timed out after $timeout_s s: $*"
    exit $rc
  fi
  [ "$mode" = native ] && die "$native_reason"
fi

# --- QEMU guest -------------------------------------------------------------

missing=()
command -v qemu-system-x86_64 >/dev/null || missing+=(qemu-system-x86)
command -v modprobe >/dev/null || missing+=(kmod)
if [ ! -x /bin/busybox ] || ldd /bin/busybox >/dev/null 2>&1; then
  missing+=(busybox-static)  # the initramfs has no libc: a static busybox
fi
kernel=${OSFTDE_VCAN_KERNEL:-}
if [ -z "$kernel" ]; then
  for f in /boot/vmlinuz-*; do
    [ -e "$f" ] || continue
    v=${f#/boot/vmlinuz-}
    compgen -G "/lib/modules/$v/kernel/drivers/net/can/vcan.ko*" >/dev/null && kernel="$kernel $v"
  done
  kernel=$(printf '%s\n' $kernel | sort -V | tail -n 1)
fi
if [ -n "${OSFTDE_VCAN_KERNEL:-}" ] && [ ! -e "/boot/vmlinuz-$kernel" ]; then
  die "OSFTDE_VCAN_KERNEL=$kernel: no /boot/vmlinuz-$kernel"
fi
[ -n "$kernel" ] || missing+=(linux-image-amd64)
if [ ${#missing[@]} -gt 0 ]; then
  die "${native_reason:-guest mode asked for}, and the QEMU guest needs ${missing[*]}:" \
      "apt-get install qemu-system-x86 linux-image-amd64 busybox-static kmod"
fi
[ -r "/boot/vmlinuz-$kernel" ] || die "cannot read /boot/vmlinuz-$kernel (run as root, or make it readable)"

mods=()  # .ko paths in load order, each once
for m in virtio_pci 9pnet_virtio 9p vcan can_raw; do
  deps=$(modprobe -S "$kernel" --show-depends "$m" 2>&1) || die "modprobe -S $kernel --show-depends $m: $deps"
  while read -r word path _; do
    [ "$word" = insmod ] || continue  # "builtin <name>": nothing to load
    case " ${mods[*]} " in *" $path "*) ;; *) mods+=("$path") ;; esac
  done <<<"$deps"
done

# The guest's /init. Kernel parameters with '=' that the kernel does not know
# reach init as environment variables: osftde_job names the job directory.
read -r -d '' init_script <<'INIT'
#!/bin/busybox sh
/bin/busybox mkdir -p /dev /proc /sys /mnt
/bin/busybox mount -t devtmpfs devtmpfs /dev
exec </dev/console >/dev/console 2>&1
/bin/busybox --install -s /bin
export PATH=/bin
fail() { echo "vcan guest: $*"; sync; poweroff -f; }
mount -t proc proc /proc
for m in $(cat /modules/order); do insmod "/modules/$m" || fail "insmod $m failed"; done
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144,cache=${osftde_9p_cache:-none} hostroot /mnt || fail "9p mount of the host's / failed"
[ -n "${osftde_job:-}" ] && [ -f "/mnt$osftde_job/guest.sh" ] || fail "no job (osftde_job=${osftde_job:-})"
mount -t proc proc /mnt/proc
mount -t sysfs sysfs /mnt/sys
mount -t devtmpfs devtmpfs /mnt/dev
mkdir -p /mnt/dev/pts /mnt/dev/shm
mount -t devpts devpts /mnt/dev/pts
mount -t tmpfs tmpfs /mnt/dev/shm
chroot /mnt /bin/bash "$osftde_job/guest.sh" || echo "vcan guest: guest.sh failed ($?)"
sync
poweroff -f
INIT

key=$( { echo "$kernel"; printf '%s\n' "${mods[@]}"; echo "$init_script"; } | sha256sum | cut -c1-16)
initrd="$cache/initrd-$kernel-$key.cpio.gz"
if [ ! -s "$initrd" ]; then
  mkdir -p "$cache" || die "cannot create $cache"
  stage=$(mktemp -d "$cache/stage.XXXXXX") || die "cannot create a directory in $cache"
  mkdir -p "$stage/root/bin" "$stage/root/modules"
  cp /bin/busybox "$stage/root/bin/busybox"
  n=0
  for path in "${mods[@]}"; do
    n=$((n + 1))
    base=$(basename "$path")
    name=$(printf '%02d-%s' "$n" "${base%%.ko*}.ko")
    case "$path" in
      *.ko) cp "$path" "$stage/root/modules/$name" ;;
      *.ko.xz) xz -dc "$path" >"$stage/root/modules/$name" ;;
      *.ko.zst) zstd -qdc "$path" >"$stage/root/modules/$name" ;;
      *.ko.gz) gzip -dc "$path" >"$stage/root/modules/$name" ;;
      *) die "unknown module file $path" ;;
    esac || die "cannot unpack $path"
    echo "$name" >>"$stage/root/modules/order"
  done
  printf '%s\n' "$init_script" >"$stage/root/init"
  chmod 755 "$stage/root/init"
  (cd "$stage/root" && find . | /bin/busybox cpio -o -H newc 2>/dev/null | gzip -1) >"$stage/initrd" ||
    die "building the initramfs failed"
  rm -f "$cache"/initrd-*.cpio.gz  # older kernels or scripts
  mv "$stage/initrd" "$initrd"
  rm -rf "$stage"
  say "built $initrd (kernel $kernel, ${#mods[@]} modules)"
fi

job=$(mktemp -d "${TMPDIR:-/tmp}/vcan_run.XXXXXX") || die "cannot create a job directory"
job=$(cd "$job" && pwd -P)
{
  for v in PATH HOME LANG LC_ALL TZ TERM TMPDIR ASAN_OPTIONS UBSAN_OPTIONS LSAN_OPTIONS $(compgen -e | grep '^OSFTDE_'); do
    [ -n "${!v+x}" ] && printf 'export %s=%q\n' "$v" "${!v}"
  done
  printf 'cd %q || exit 125\n' "$PWD"
  printf 'exec'
  printf ' %q' "$@"
  printf '\n'
} >"$job/cmd.sh"
{
  printf 'job=%q\n' "$job"
  printf 'export OSFTDE_VCAN=%q\n' "$ifaces"
  cat <<'GUEST'
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
for i in ${OSFTDE_VCAN//,/ }; do
  if ! ip link add dev "$i" type vcan || ! ip link set dev "$i" up; then
    echo "vcan_run: cannot bring up $i in the guest" >>"$job/out.log"
    echo 125 >"$job/rc"
    exit 0
  fi
done
ip link set dev lo up
cut -d" " -f1 /proc/uptime >"$job/started"
bash "$job/cmd.sh" >>"$job/out.log" 2>&1 </dev/null
echo $? >"$job/rc"
cut -d" " -f1 /proc/uptime >"$job/finished"
GUEST
} >"$job/guest.sh"
: >"$job/out.log"

# The guest's page cache for the shared files: "loose" halves the time an
# exec of a host binary takes (measured: ip 1.0 -> 0.4 s, the socketcan check
# 2.5 -> 1.3 s), at the price that a file the host changes while the guest
# runs may be seen stale. "none" is coherent.
p9_cache=${OSFTDE_VCAN_9P_CACHE:-loose}
case "$p9_cache" in none|loose|mmap) ;; *) die "OSFTDE_VCAN_9P_CACHE must be none, loose or mmap" ;; esac
# 9p as the host user: passthrough keeps the guest's root-owned files root's
# when we are root; otherwise "none" (ownership changes are not attempted).
security=none
[ "$(id -u)" = 0 ] && security=passthrough
t0=$(date +%s.%N)
timeout -k 5 "$timeout_s" qemu-system-x86_64 -accel tcg -cpu max -smp "${OSFTDE_VCAN_GUEST_CPUS:-2}" \
  -m "${OSFTDE_VCAN_GUEST_MEM:-2048}" -nographic -no-reboot -nic none \
  -kernel "/boot/vmlinuz-$kernel" -initrd "$initrd" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 osftde_job=$job osftde_9p_cache=$p9_cache" \
  -virtfs "local,path=/,mount_tag=hostroot,security_model=$security,multidevs=remap,id=hostroot" \
  </dev/null >"$job/console.log" 2>&1 &
qemu=$!
tail -n +1 -s 0.2 --pid=$qemu -f "$job/out.log" &
tailer=$!
# Killed ourselves (ctest's timeout, ^C): take the guest along.
trap 'kill $qemu $tailer 2>/dev/null; say "interrupted; the guest was stopped"; exit 130' INT TERM HUP
wait $qemu
qemu_rc=$?
wait $tailer
t1=$(date +%s.%N)

if [ -s "$job/rc" ]; then
  rc=$(cat "$job/rc")
  if [ -s "$job/started" ] && [ -s "$job/finished" ]; then
    awk -v t0="$t0" -v t1="$t1" -v s="$(cat "$job/started")" -v f="$(cat "$job/finished")" 'BEGIN {
      printf "vcan_run: QEMU guest (kernel '"$kernel"'): boot and shutdown %.1f s (kernel uptime %.1f s at the command), command %.1f s, total %.1f s\n",
             (t1 - t0) - (f - s), s, f - s, t1 - t0 }' >&2
  fi
  rm -rf "$job"
  exit "$rc"
fi
if [ $qemu_rc -eq 124 ] || [ $qemu_rc -eq 137 ]; then
  say "timed out after $timeout_s s (guest killed): $*; console: $job/console.log"
  exit 124
fi
say "the guest ended without the command's exit code (qemu exit $qemu_rc); last console lines ($job/console.log):"
tail -n 25 "$job/console.log" >&2
exit 125
