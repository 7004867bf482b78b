#!/bin/sh
# Bring up SocketCAN can0 at 500 kbit/s for an AgileX base (CAN 2.0B, protocol V2).
# Usage: sudo drivers/bringup_can0.sh [IFACE] [BITRATE]   (defaults: can0 500000)
# Then: base_driver with ~bus {interface: socketcan, channel: can0, bitrate: 500000}.
set -eu
IFACE="${1:-can0}"
BITRATE="${2:-500000}"
if ! ip link show "$IFACE" >/dev/null 2>&1; then
    # USB-CAN adapters (gs_usb, the one AgileX ships) need the module first.
    modprobe gs_usb 2>/dev/null || true
    sleep 1
fi
if ! ip link show "$IFACE" >/dev/null 2>&1; then
    echo "bringup_can0: no interface $IFACE (is the USB-CAN adapter plugged in?)" >&2
    exit 1
fi
ip link set "$IFACE" down 2>/dev/null || true
ip link set "$IFACE" type can bitrate "$BITRATE"
ip link set "$IFACE" up
echo "bringup_can0: $IFACE up at $BITRATE bit/s"
