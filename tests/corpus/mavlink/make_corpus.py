#!/usr/bin/env python3
"""Writes the malformed-MAVLink corpus (*.hex) next to this script.

Each file is hex text (whitespace and '#' comments ignored). Its '# expect:' line lists parser
counters the test checks exactly (mavlink_codec_test, MavlinkCorpus). Frames are built here with
an independent implementation of the X.25 CRC, so the corpus also cross-checks our encoder.
Run it again only to change the corpus; the .hex files are what the tests read.
"""
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
CRC_EXTRA = {0: 50, 30: 39, 32: 185, 33: 104, 74: 20, 76: 152, 77: 143, 82: 49, 1: 124}


def x25(data, crc=0xFFFF):
    for b in data:
        tmp = b ^ (crc & 0xFF)
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def v2(msgid, payload, seq=0, sysid=1, compid=1, incompat=0, signature=b"", truncate=True,
       length=None):
    if truncate:
        while len(payload) > 1 and payload[-1] == 0:
            payload = payload[:-1]
    n = len(payload) if length is None else length
    hdr = bytes([0xFD, n, incompat, 0, seq, sysid, compid, msgid & 0xFF, (msgid >> 8) & 0xFF,
                 (msgid >> 16) & 0xFF])
    crc = x25(hdr[1:] + payload)
    crc = x25(bytes([CRC_EXTRA.get(msgid, 0)]), crc)
    return hdr + payload + struct.pack("<H", crc) + signature


def v1(msgid, payload, seq=0, sysid=1, compid=1):
    hdr = bytes([0xFE, len(payload), seq, sysid, compid, msgid])
    crc = x25(hdr[1:] + payload)
    crc = x25(bytes([CRC_EXTRA[msgid]]), crc)
    return hdr + payload + struct.pack("<H", crc)


def heartbeat(custom_mode=0x03040000, type_=1, autopilot=12, base_mode=0x9D, status=4):
    return struct.pack("<IBBBBB", custom_mode, type_, autopilot, base_mode, status, 3)


def write(name, comment, expect, data):
    with open(os.path.join(HERE, name + ".hex"), "w") as f:
        f.write("# " + comment + "\n")
        f.write("# expect: " + " ".join(f"{k}={v}" for k, v in expect.items()) + "\n")
        for i in range(0, len(data), 32):
            f.write(data[i:i + 32].hex(" ") + "\n")


def main():
    hb = v2(0, heartbeat())
    write("valid_heartbeat", "one valid HEARTBEAT", {"frames": 1, "crc_errors": 0}, hb)
    bad = bytearray(hb)
    bad[-1] ^= 0x55
    write("crc_error", "HEARTBEAT with a corrupted checksum byte",
          {"frames": 0, "crc_errors": 1}, bytes(bad))
    bad = bytearray(hb)
    bad[12] ^= 0x01
    write("payload_bit_flip", "HEARTBEAT with one payload bit flipped",
          {"frames": 0, "crc_errors": 1}, bytes(bad))
    write("truncated", "a HEARTBEAT cut off in its payload", {"frames": 0, "crc_errors": 0},
          hb[:12])
    rng = random.Random(7)
    garbage = bytes(b for b in (rng.randrange(256) for _ in range(200)) if b not in (0xFD, 0xFE))
    write("garbage_then_valid", "random bytes without start bytes, then a valid HEARTBEAT",
          {"frames": 1, "crc_errors": 0, "bytes_skipped": len(garbage)}, garbage + hb)
    # A false STX whose header claims a HEARTBEAT: its CRC fails, the parser resyncs one byte on.
    write("false_stx_known_id", "a false HEARTBEAT header right before a valid HEARTBEAT",
          {"frames": 1, "crc_errors": 1}, hb[:10] + hb)
    # A false STX whose header claims an unknown id: not followed by a start byte where it would
    # end, so it is garbage, not a frame to skip whole.
    write("false_stx_unknown_id", "0xFD 0x09 0x00 0x00 (reads as unknown id 65536) before a valid "
          "HEARTBEAT", {"frames": 1, "crc_errors": 0, "unknown_msgid": 0},
          bytes([0xFD, 0x09, 0x00, 0x00]) + hb)
    flags = bytearray(hb)
    flags[2] = 0x02
    write("bad_incompat_flags", "incompat_flags 0x02 (unknown feature): must be dropped",
          {"frames": 0, "bad_flags": 1}, bytes(flags))
    write("overlong_heartbeat", "HEARTBEAT claiming 20 payload bytes (max 9)",
          {"frames": 0, "bad_length": 1},
          v2(0, heartbeat() + bytes(range(1, 12)), truncate=False))
    sys_status = struct.pack("<IIIHHhHHHHHHb", 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13)
    write("unknown_then_valid", "a well-formed SYS_STATUS (not decoded), then a HEARTBEAT",
          {"frames": 1, "unknown_msgid": 1, "crc_errors": 0}, v2(1, sys_status) + hb)
    write("signed", "a signed HEARTBEAT (signature accepted unchecked)",
          {"frames": 1, "signed_frames": 1},
          v2(0, heartbeat(), incompat=1, signature=bytes(range(13))))
    write("v1_heartbeat", "a MAVLink 1 HEARTBEAT", {"frames": 1, "v1_frames": 1},
          v1(0, heartbeat()))
    write("seq_gap", "HEARTBEATs with seq 0 then 5: four frames lost",
          {"frames": 2, "seq_gaps": 4}, v2(0, heartbeat(), seq=0) + v2(0, heartbeat(), seq=5))
    write("all_start_bytes", "300 bytes of 0xFD", {"frames": 0}, bytes([0xFD]) * 300)
    sat = struct.pack("<I4f4fBBB", 1, 1, 0, 0, 0, 0, 0, 0, 0.5, 1, 1, 7)
    write("attitude_target_no_extension", "SET_ATTITUDE_TARGET of 39 bytes (no thrust_body)",
          {"frames": 1}, v2(82, sat, truncate=False))
    mixed = bytearray()
    for i in range(20):
        f = bytearray(v2(0, heartbeat(), seq=i))
        if i % 3 == 1:
            f[-2] ^= 0xFF
        mixed += f
    write("every_third_corrupt", "20 HEARTBEATs, 7 of them with a bad CRC",
          {"frames": 13, "crc_errors": 7}, bytes(mixed))


if __name__ == "__main__":
    main()
