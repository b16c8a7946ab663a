"""Reference implementations of the adverb effects, written from docs/effects.md
(the contract), not from the Rust plugins. Float64 NumPy, vectorised where NumPy is natural:
these are also the baseline the chain benchmark compares against.

Every function maps one channel (a 1-D array) or a motion (dict) to a new one.
A motion here is {"rate_hz": float, "names": [str], "data": 2-D array (channels x frames),
"speed": list[int] | None, "durations": list[float] | None (seconds per frame; None: 1 / rate)}.
"""

import numpy as np

SNAP = 1e-9  # resample/timewarp: positions this close to a whole frame are that frame


# ---------------------------------------------------------------------------- kb-interp
def kb_interp(p, steps=7, tension=0.0, continuity=0.0, bias=0.0):
    p = np.asarray(p, dtype=np.float64)
    n = len(p)
    if n < 2:
        return p.copy()
    t, c, b = tension, continuity, bias
    ext = np.concatenate([[p[0]], p, [p[-1]]])  # P[-1] = P[0], P[n] = P[n-1]
    prev, p0, p1, nxt = ext[:-3], ext[1:-2], ext[2:-1], ext[3:]
    t1 = (1 - t) * (1 - c) * (1 + b) / 2 * (p0 - prev) + (1 - t) * (1 + c) * (1 - b) / 2 * (p1 - p0)
    t2 = (1 - t) * (1 + c) * (1 + b) / 2 * (p1 - p0) + (1 - t) * (1 - c) * (1 - b) / 2 * (nxt - p1)
    s = np.arange(steps + 1) / (steps + 1)
    h1, h2, h3, h4 = 2 * s**3 - 3 * s**2 + 1, -2 * s**3 + 3 * s**2, s**3 - 2 * s**2 + s, s**3 - s**2
    seg = (np.outer(p0, h1) + np.outer(p1, h2) + np.outer(t1, h3) + np.outer(t2, h4)).ravel()
    return np.concatenate([seg, [p[-1]]])


def kb_interp_motion(m, steps=7, tension=0.0, continuity=0.0, bias=0.0, keep_duration=False):
    n = m["data"].shape[1]
    if n < 2:
        return dict(m)
    data = np.array([kb_interp(ch, steps, tension, continuity, bias) for ch in m["data"]])
    speed = m["speed"]
    if speed is not None:
        speed = [s for s in speed[:-1] for _ in range(steps + 1)] + [speed[-1]]
    rate = m["rate_hz"] * (steps + 1) if keep_duration else m["rate_hz"]
    durations = m.get("durations")
    if durations is not None:
        # The move into keyframe i+1 took d[i+1]: each of the steps+1 frames that now make it
        # lasts as long (or shares it with keep_duration); the first keyframe keeps its own.
        scale = 1 / (steps + 1) if keep_duration else 1
        durations = [durations[0]] + [d * scale for d in durations[1:] for _ in range(steps + 1)]
    return {**m, "data": data, "speed": speed, "rate_hz": rate, "durations": durations}


# ---------------------------------------------------------------------------- resample
def resample_positions(n, rate, keep_last=False):
    if n == 0:
        return np.zeros(0)
    end = n - 1
    count = int(np.floor((end + SNAP) / rate)) + 1
    xs = np.minimum(np.arange(count) * rate, end)
    if keep_last and xs[-1] < end - SNAP:
        xs = np.append(xs, end)
    return xs


def resample_motion(m, rate=1.0, keep_last=False):
    n = m["data"].shape[1]
    xs = resample_positions(n, rate, keep_last)
    data = np.array([np.interp(xs, np.arange(n), ch) for ch in m["data"]]).reshape(len(m["names"]), len(xs))
    at = [int(np.floor(x + SNAP)) for x in xs]  # the frame at or just before each position
    speed = m["speed"]
    if speed is not None:
        speed = [speed[i] for i in at]
    durations = m.get("durations")
    if durations is not None:
        durations = [durations[i] for i in at]
    return {**m, "data": data, "speed": speed, "durations": durations}


# ---------------------------------------------------------------------------- multires
KERNEL = np.array([1 / 16, 1 / 4, 3 / 8, 1 / 4, 1 / 16])


def _index(q, m, boundary):
    if boundary == "clamp":
        return np.clip(q, 0, m - 1)
    if m == 1:
        return np.zeros_like(q)
    period = 2 * (m - 1)
    r = np.mod(q, period)
    return np.where(r > m - 1, period - r, r)


def multires_bands(p, boundary="clamp"):
    """[L_0, ..., L_{fb-1}], G_fb."""
    g = np.asarray(p, dtype=np.float64)
    m = len(g)
    fb = int(np.floor(np.log2(m))) if m >= 2 else 0
    i = np.arange(m)
    bands = []
    for k in range(fb):
        d = 2**k
        nxt = sum(KERNEL[j + 2] * g[_index(i + j * d, m, boundary)] for j in range(-2, 3))
        bands.append(g - nxt)
        g = nxt
    return bands, g


def multires(p, gains=(), boundary="clamp"):
    bands, rest = multires_bands(p, boundary)
    if len(gains) > len(bands):
        raise ValueError(f"{len(gains)} gains given, but the motion has {len(bands)} bands")
    out = rest.copy()
    for k, band in enumerate(bands):
        out += (gains[k] if k < len(gains) else 1.0) * band
    return out


def multires_motion(m, gains=(), boundary="clamp"):
    data = np.array([multires(ch, gains, boundary) for ch in m["data"]]).reshape(m["data"].shape)
    return {**m, "data": data}


# ---------------------------------------------------------------------------- waveshape
def table_eval(table, x):
    xs, ys = np.array([p[0] for p in table]), np.array([p[1] for p in table])
    return np.interp(x, xs, ys)  # held constant outside, as the contract says


def waveshape(p, mode="transfer", table=((-1, -1), (1, 1)), mix=1.0):
    p = np.asarray(p, dtype=np.float64)
    n = len(p)
    if n == 0:
        return p.copy()
    lo, hi = p.min(), p.max()
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    tau = np.zeros(1) if n == 1 else np.arange(n) / (n - 1)
    if mode == "transfer":
        shaped = p.copy() if half == 0 else mid + half * table_eval(table, (p - mid) / half)
    elif mode == "add":
        shaped = p + half * table_eval(table, tau)
    elif mode == "gain":
        mean = p.mean()
        shaped = mean + (p - mean) * (1 + table_eval(table, tau))
    else:
        raise ValueError(mode)
    return p + mix * (shaped - p)


def preset_table(name, amplitude=0.5, cycles=2.0, center=0.5, width=0.15, points=65):
    x = np.linspace(0, 1, points)
    if name == "sine":
        y = amplitude * np.sin(2 * np.pi * cycles * x)
    elif name == "bell":
        y = amplitude * np.exp(-0.5 * ((x - center) / width) ** 2)
    else:
        raise ValueError(name)
    return list(zip(x, y))


def duration_s(m):
    """Seconds from the first frame to the last: the durations before the last, or (n-1)/rate."""
    n = m["data"].shape[1]
    if m.get("durations") is not None:
        return float(sum(m["durations"][: max(n - 1, 0)]))
    return max(n - 1, 0) / m["rate_hz"]


def waveshape_motion(m, mode="transfer", table=((-1, -1), (1, 1)), mix=1.0, preset="none",
                     cycles_per_second=0.0, channels="", **preset_args):
    if preset != "none":
        if preset == "sine" and cycles_per_second > 0:
            preset_args["cycles"] = cycles_per_second * duration_s(m)
        table = preset_table(preset, **preset_args)
    wanted = [c.strip() for c in channels.split(",") if c.strip()]
    data = np.array([waveshape(ch, mode, table, mix) if not wanted or name in wanted else ch
                     for name, ch in zip(m["names"], m["data"])]).reshape(m["data"].shape)
    return {**m, "data": data}


# ---------------------------------------------------------------------------- posture
def posture_motion(m, offsets=(), weight=1.0):
    if len(offsets) == 0:
        return dict(m)
    return {**m, "data": m["data"] + weight * np.asarray(offsets, dtype=np.float64)[:, None]}


def posture_offsets(names, posture, home):
    """offset = posture angle - home angle for each joint the posture names, 0 elsewhere."""
    return [posture[n] - home[n] if n in posture and n in home else 0.0 for n in names]


# ---------------------------------------------------------------------------- displace
def natural_spline(xs, ys, n):
    """The natural cubic spline through (xs, ys), sampled at 0..n-1 (solved densely)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    k = len(xs)
    h = np.diff(xs)
    a = np.zeros((k, k))
    r = np.zeros(k)
    a[0, 0] = a[-1, -1] = 1.0  # natural ends: M = 0
    for i in range(1, k - 1):
        a[i, i - 1], a[i, i], a[i, i + 1] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        r[i] = 6 * ((ys[i + 1] - ys[i]) / h[i] - (ys[i] - ys[i - 1]) / h[i - 1])
    mm = np.linalg.solve(a, r)
    x = np.arange(n, dtype=float)
    j = np.clip(np.searchsorted(xs, x, side="right"), 1, k - 1) - 1
    hj = h[j]
    aa, bb = (xs[j + 1] - x) / hj, (x - xs[j]) / hj
    return aa * ys[j] + bb * ys[j + 1] + ((aa**3 - aa) * mm[j] + (bb**3 - bb) * mm[j + 1]) * hj**2 / 6


def displace_motion(m, points=(), channels=""):
    if len(points) == 0:
        return dict(m)
    n = m["data"].shape[1]
    xs = [0.0] + [p[0] for p in points] + [n - 1.0]
    ys = [0.0] + [p[1] for p in points] + [0.0]
    offset = natural_spline(xs, ys, n)
    wanted = [c.strip() for c in channels.split(",") if c.strip()]
    data = m["data"].copy()
    for i, name in enumerate(m["names"]):
        if not wanted or name in wanted:
            data[i] += offset
    return {**m, "data": data}


# ---------------------------------------------------------------------------- timewarp
def timewarp_motion(m, table=((0, 0), (1, 1))):
    n = m["data"].shape[1]
    if n == 0:
        return dict(m)
    last = n - 1
    u = np.zeros(1) if n == 1 else np.arange(n) / last
    xs = np.clip(table_eval(table, u) * last, 0, last)
    data = np.array([np.interp(xs, np.arange(n), ch) for ch in m["data"]]).reshape(m["data"].shape)
    speed = m["speed"]
    if speed is not None:
        speed = [speed[int(np.floor(x))] for x in xs]
    durations = m.get("durations")
    if durations is not None:
        durations = [durations[int(np.floor(x))] for x in xs]
    return {**m, "data": data, "speed": speed, "durations": durations}


# ---------------------------------------------------------------------------- mirror
def mirror_pairs(pairs):
    """joint -> (partner, a, b, side) from a robot profile's `mirror` list, in its order: a pair
    gives its left joint, then its right; `N - x` is a = N, b = -1, and `x` is a = 0, b = 1."""
    table = {}
    for p in pairs:
        text = p["angle"].replace(" ", "")
        a, b = (0.0, 1.0) if text == "x" else (float(text[: -len("-x")]), -1.0)
        if "centre" in p:
            table[p["centre"]] = (p["centre"], a, b, 0)
        else:
            table[p["left"]] = (p["right"], a, b, -1)
            table[p["right"]] = (p["left"], a, b, 1)
    return table


def mirror_motion(m, pairs=(), home=None, side="swap"):
    """Each channel's missing partner added at home (in the pairs' order), then every channel
    the side asks for (swap: all; left-to-right: the right ones; right-to-left: the left ones)
    set to a + b * its partner, all read from the widened input."""
    table = mirror_pairs(pairs)
    names = list(m["names"])
    rows = [np.asarray(r, dtype=np.float64) for r in m["data"]]
    frames = m["data"].shape[1]
    for joint, (partner, _, _, _) in table.items():
        if joint in names and partner not in names:
            names.append(partner)
            rows.append(np.full(frames, float(home[partner])))
    data = np.array(rows, dtype=np.float64).reshape(len(names), frames)
    out = data.copy()
    for i, n in enumerate(names):
        if n not in table:
            continue
        partner, a, b, s = table[n]
        if side == "swap" or (side == "left-to-right" and s == 1) or (side == "right-to-left" and s == -1):
            out[i] = a + b * data[names.index(partner)]
    return {**m, "names": names, "data": out}


EFFECTS = {
    "kb-interp": kb_interp_motion,
    "resample": resample_motion,
    "multires": multires_motion,
    "waveshape": waveshape_motion,
    "posture": posture_motion,
    "displace": displace_motion,
    "timewarp": timewarp_motion,
    "mirror": mirror_motion,
}


# ---------------------------------------------------------------------------- adverb CSV
def read_csv(path):
    rate, names, rows = 20.0, None, []
    for line in open(path):
        line = line.strip()
        if line.startswith("#"):
            body = line[1:].strip()
            if body.startswith("rate_hz:"):
                rate = float(body.split(":", 1)[1])
            continue
        if not line:
            continue
        cells = [c.strip() for c in line.split(",")]
        if names is None:
            names = cells
        else:
            rows.append(cells)
    speed_col = names.index("speed") if "speed" in names else None
    duration_col = names.index("duration_s") if "duration_s" in names else None
    channel_cols = [i for i in range(len(names)) if i not in (speed_col, duration_col)]
    data = np.array([[float(r[i]) for r in rows] for i in channel_cols]).reshape(len(channel_cols), len(rows))
    speed = [int(r[speed_col]) for r in rows] if speed_col is not None else None
    durations = [float(r[duration_col]) for r in rows] if duration_col is not None else None
    return {"rate_hz": rate, "names": [names[i] for i in channel_cols], "data": data, "speed": speed,
            "durations": durations}


def write_csv(m, path, comment=""):
    with open(path, "w") as f:
        for line in comment.splitlines():
            f.write(f"# {line}\n")
        f.write(f"# rate_hz: {m['rate_hz']!r}\n")
        durations = m.get("durations")
        header = list(m["names"]) + (["speed"] if m["speed"] is not None else [])
        header += ["duration_s"] if durations is not None else []
        f.write(",".join(header) + "\n")
        for k in range(m["data"].shape[1]):
            cells = [repr(float(v)) for v in m["data"][:, k]]
            if m["speed"] is not None:
                cells.append(str(m["speed"][k]))
            if durations is not None:
                cells.append(repr(float(durations[k])))
            f.write(",".join(cells) + "\n")
