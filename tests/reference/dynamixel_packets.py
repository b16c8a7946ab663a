#!/usr/bin/env python3
"""Dynamixel packets built by hand, independently of adverb's codec
(engine/robot/src/dynamixel.rs): every instruction the driver uses, in Protocol 1.0 and 2.0, with
its checksum (1.0: the inverted low byte of the sum) or CRC-16 (2.0: polynomial 0x8005, start 0,
most significant bit first, computed bit by bit below) and 2.0's byte stuffing.

Where a packet is one of ROBOTIS's worked examples (the e-manual's Protocol 2.0 page: ping, read,
write, sync write, sync read, reboot and the status packets), the bytes below are the manual's and the
script checks its CRC gives them.

Writes tests/fixtures/dynamixel/packets.csv: name, protocol, hex bytes.

    python3 tests/reference/dynamixel_packets.py           # (re)write the table
    python3 tests/reference/dynamixel_packets.py --check   # fail if the committed table differs
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "tests" / "fixtures" / "dynamixel" / "packets.csv"


def crc16(data):
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def stuff(body):
    """After every FF FF FD in the instruction and parameters, one more FD."""
    out = []
    for b in body:
        out.append(b)
        if out[-3:] == [0xFF, 0xFF, 0xFD]:
            out.append(0xFD)
    return out


def v2(ident, instruction, params):
    body = stuff([instruction] + list(params))
    length = len(body) + 2
    packet = [0xFF, 0xFF, 0xFD, 0x00, ident, length & 0xFF, length >> 8] + body
    crc = crc16(packet)
    return packet + [crc & 0xFF, crc >> 8]


def v1(ident, instruction, params):
    body = [ident, len(params) + 2, instruction] + list(params)
    return [0xFF, 0xFF] + body + [~sum(body) & 0xFF]


def le16(v):
    return [v & 0xFF, v >> 8]


def le32(v):
    return [(v >> s) & 0xFF for s in (0, 8, 16, 24)]


PACKETS = [
    # Protocol 2.0, the e-manual's examples.
    ("ping", 2, v2(1, 0x01, [])),
    ("ping-status", 2, v2(1, 0x55, [0x00] + le16(1030) + [0x26])),
    ("read", 2, v2(1, 0x02, le16(132) + le16(4))),
    ("read-status", 2, v2(1, 0x55, [0x00] + le32(166))),
    ("write", 2, v2(1, 0x03, le16(116) + le32(512))),
    ("write-status", 2, v2(1, 0x55, [0x00])),
    ("sync-write", 2, v2(0xFE, 0x83, le16(116) + le16(4) + [1] + le32(150) + [2] + le32(170))),
    ("reboot", 2, v2(1, 0x08, [])),
    ("sync-read", 2, v2(0xFE, 0x82, le16(132) + le16(4) + [1, 2])),
    # Protocol 2.0, worked here.
    ("bulk-read", 2, v2(0xFE, 0x92, [1] + le16(132) + le16(4) + [2] + le16(126) + le16(2))),
    ("stuffed-write", 2, v2(1, 0x03, le16(116) + [0xFF, 0xFF, 0xFD, 0x00])),
    ("error-status", 2, v2(3, 0x55, [0x84])),
    # Protocol 1.0 (MX and AX servos as the Poppy ships them).
    ("ping", 1, v1(1, 0x01, [])),
    ("ping-status", 1, v1(1, 0x00, [])),
    ("read", 1, v1(1, 0x02, [36, 2])),
    ("read-status", 1, v1(1, 0x00, le16(512))),
    ("write", 1, v1(1, 0x03, [30] + le16(512))),
    ("sync-write", 1, v1(0xFE, 0x83, [30, 2, 11] + le16(2048) + [12] + le16(1024))),
    ("bulk-read", 1, v1(0xFE, 0x92, [0x00, 2, 11, 36, 2, 12, 36])),
    ("reboot", 1, v1(1, 0x08, [])),
    ("error-status", 1, v1(7, 0x24, [])),
]

# The manual's bytes, for the packets it shows.
MANUAL = {
    "ping": "FF FF FD 00 01 03 00 01 19 4E",
    "ping-status": "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D",
    "read": "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15",
    "read-status": "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0",
    "write": "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89",
    "write-status": "FF FF FD 00 01 04 00 55 00 A1 0C",
    "sync-write": "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87",
    "reboot": "FF FF FD 00 01 03 00 08 2F 4E",
    "sync-read": "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA",
}


def hexes(packet):
    return " ".join(f"{b:02X}" for b in packet)


def table():
    for name, protocol, packet in PACKETS:
        if protocol == 2 and name in MANUAL:
            assert hexes(packet) == MANUAL[name], (name, hexes(packet), MANUAL[name])
    rows = ["name,protocol,bytes"]
    rows += [f"{name},{protocol},{hexes(packet)}" for name, protocol, packet in PACKETS]
    return "\n".join(rows) + "\n"


def main():
    text = table()
    if "--check" in sys.argv:
        ok = TABLE.read_text() == text
        print(f"{'ok' if ok else 'DIFFERS'}: {TABLE.relative_to(ROOT)}")
        sys.exit(0 if ok else 1)
    TABLE.parent.mkdir(parents=True, exist_ok=True)
    TABLE.write_text(text)
    print(f"wrote {TABLE.relative_to(ROOT)}: {len(PACKETS)} packets")


if __name__ == "__main__":
    main()
