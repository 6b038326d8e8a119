#!/usr/bin/env python3
"""Seeds for fuzz_can_frames: the candump logs of corpus/candump in the
target's frame form (fuzz_can_frames.c describes it), and mixes of their
classic and FD samples of node 1, as adisd switching modes would send them.

    tests/fuzz/make_can_frames_seeds.py   # rewrites tests/fuzz/corpus/can_frames
"""
import pathlib
import re

HERE = pathlib.Path(__file__).resolve().parent
LOGS = HERE / "corpus" / "candump"
OUT = HERE / "corpus" / "can_frames"

# fuzz_can_frames.c's kinds 0..8, for node 1
KINDS = [0x181, 0x281, 0x381, 0x481, 0x4C1, 0x1C1, 0x2C1, 0x3C1, 0x141]
LINE = re.compile(r"^\(\d+\.\d+\) \S+ ([0-9A-Fa-f]{3})(##?)([0-9A-Fa-f]*)$")


def frames(path):
    """(id, fd, payload) of every whole classic or FD line of a candump log."""
    out = []
    for line in path.read_text().splitlines():
        m = LINE.match(line)
        if not m:
            continue
        can_id, fd, hexdata = int(m.group(1), 16), m.group(2) == "##", m.group(3)
        if fd:
            hexdata = hexdata[1:]  # the FD flags nibble
        if len(hexdata) % 2 == 0:
            out.append((can_id, fd, bytes.fromhex(hexdata)))
    return out


def encode(frame_list, setup=0):
    """The fuzz input: setup byte, then each frame as its kind and payload."""
    b = bytearray([setup])
    for can_id, fd, data in frame_list:
        shape = (64 if data and len(data) > 32 else 32) if fd else 8
        if can_id in KINDS and len(data) == shape:
            b.append(KINDS.index(can_id) | (0x10 if shape == 64 else 0))
        else:  # any other frame: id, length, flags spelt out
            b += bytes([0x0F, can_id >> 8, can_id & 0xFF, len(data), 0x01 if fd else 0])
        b += data
    return bytes(b)


def mixed(classic, fd, run):
    """Samples in runs of `run`, alternately from the classic and the FD log:
    both count from sequence 0 on the same emulator clock, and every frame's
    first byte is its sample's counter (the logs are shorter than 256)."""
    by_sample = {}
    for src, flist in (("classic", classic), ("fd", fd)):
        for can_id, is_fd, data in flist:
            if data and not (src == "fd" and can_id == 0x4C1):  # one set of HEALTH pages
                by_sample.setdefault((data[0], src), []).append((can_id, is_fd, data))
    out = []
    for k in sorted({k for k, _ in by_sample}):
        out += by_sample.get((k, "classic" if (k // run) % 2 == 0 else "fd"), [])
    return out


def main():
    OUT.mkdir(exist_ok=True)
    for old in OUT.glob("*.bin"):
        old.unlink()
    logs = {p.stem: frames(p) for p in sorted(LOGS.glob("*.log"))}
    for name, flist in logs.items():
        (OUT / f"{name}.bin").write_bytes(encode(flist))
    classic, fd = logs["session_head"], logs["fd_head"]
    for run, setup in ((1, 0), (4, 2), (5, 1)):
        (OUT / f"mixed_run{run}.bin").write_bytes(encode(mixed(classic, fd, run), setup))


if __name__ == "__main__":
    main()
