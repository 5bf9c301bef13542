#!/usr/bin/env python3
"""Bytes per sample of the measured series columns under several encodings (docs/database.md,
"Time series: the choice"). Usage: compare_encodings.py SERIES.csv [SAMPLES]
Uses the zstd command line tool; blocks of 4096 samples as the Store writes them."""
import csv, struct, subprocess, sys

STORED = ["time", "phi", "Z", "fabric_xx", "fabric_yy", "fabric_zz", "fabric_xy", "fabric_xz",
          "fabric_yz", "ke", "lx", "ly", "lz", "xy", "xz", "yz", "sigma_xx", "sigma_yy",
          "sigma_zz", "sigma_xy", "sigma_xz", "sigma_yz"]
BLOCK = 4096


def zstd(data, level):
    return len(subprocess.run(["zstd", f"-{level}", "-c", "-q"], input=data,
                              capture_output=True, check=True).stdout)


def u64(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def shuffle(words):
    raw = struct.pack(f"<{len(words)}Q", *words)
    n = len(words)
    return bytes(raw[j * 8 + k] for k in range(8) for j in range(n))


def main():
    path = sys.argv[1]
    limit = int(sys.argv[2]) if len(sys.argv) > 2 else 4 * BLOCK
    with open(path) as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [r for _, r in zip(range(limit), reader)]
    n_total = len(rows)
    text = sum(len(",".join(r)) + 1 for r in rows)
    col = {c: [float(r[header.index(c)]) for r in rows] for c in STORED + ["step"]}
    totals = {}

    def add(name, nbytes):
        totals[name] = totals.get(name, 0) + nbytes

    for start in range(0, n_total, BLOCK):
        sl = slice(start, start + BLOCK)
        n = len(col["time"][sl])
        row_major = b"".join(struct.pack("<d", col[c][sl][i]) for i in range(n) for c in STORED)
        add("row-major doubles, zstd -3", zstd(row_major, 3))
        for c in STORED:
            v = col[c][sl]
            bits = [u64(x) for x in v]
            xor = [bits[0]] + [bits[i] ^ bits[i - 1] for i in range(1, n)]
            if c == "phi":
                V = [col["lx"][sl][i] * col["ly"][sl][i] * col["lz"][sl][i] for i in range(n)]
                pred = [bits[0]] + [bits[i] ^ u64(v[i - 1] * (V[i - 1] / V[i])) for i in range(1, n)]
            elif c == "Z":
                k = [round(x * 1000) for x in v]
                pred = [(k[0] << 1)] + [((k[i] - k[i - 1]) << 1) & (2**64 - 1) for i in range(1, n)]
            else:
                pred = xor
            plain = struct.pack(f"<{n}Q", *bits)
            f32 = struct.pack(f"<{n}f", *v)
            add("columns, zstd -3", zstd(plain, 3))
            add("columns, byte shuffle, zstd -3", zstd(shuffle(bits), 3))
            add("columns, XOR previous, shuffle, zstd -3", zstd(shuffle(xor), 3))
            add("columns, transforms (shipped), shuffle, zstd -3", zstd(shuffle(pred), 3))
            add("columns, transforms, shuffle, zstd -19", zstd(shuffle(pred), 19))
            add("lossy reference: float32, zstd -3", zstd(f32, 3))
    # Other compressors on the same shuffled columns, one stream, no transform.
    import time
    stream = b"".join(shuffle([u64(x) for x in col[c]]) for c in STORED)
    others = []
    for tool in (["zstd", "-3"], ["zstd", "-19"], ["xz", "-6"], ["gzip", "-6"], ["bzip2", "-9"],
                 ["lz4", "-1"]):
        try:
            t = time.perf_counter()
            size = len(subprocess.run(tool + ["-c"], input=stream, capture_output=True,
                                      check=True).stdout)
            others.append((" ".join(tool), size, time.perf_counter() - t))
        except (OSError, subprocess.CalledProcessError):
            others.append((" ".join(tool) + " (not installed)", 0, 0))
    print(f"{path}: {n_total} samples; series.csv text {text / n_total:.1f} B/sample "
          f"(all 38 columns); raw measured columns {8 * len(STORED) + 8} B/sample")
    for name, nbytes in totals.items():
        print(f"  {name:50s} {nbytes / n_total:7.2f} B/sample")
    print("  shuffled columns as one stream, no transform:")
    for name, size, seconds in others:
        print(f"    {name:30s} {size / n_total:7.2f} B/sample  {seconds:6.3f} s")


main()
