#!/bin/sh
# Create a virtual SocketCAN interface (Linux vcan module) for tests without hardware.
# Usage: sudo drivers/bringup_vcan0.sh [IFACE]   (default vcan0)
# Then: fake_base and base_driver with ~bus {interface: socketcan, channel: vcan0}.
# Kernels without the vcan module (like the CI machines here): use the can_bus node
# (the loopback socketcand broker) instead.
set -eu
IFACE="${1:-vcan0}"
if ! modprobe vcan 2>/dev/null && ! grep -q '^vcan ' /proc/modules; then
    echo "bringup_vcan0: this kernel has no vcan module; use the can_bus broker node" >&2
    exit 1
fi
if ! ip link show "$IFACE" >/dev/null 2>&1; then
    ip link add dev "$IFACE" type vcan
fi
ip link set "$IFACE" up
echo "bringup_vcan0: $IFACE up"
