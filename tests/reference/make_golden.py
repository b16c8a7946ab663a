#!/usr/bin/env python3
"""Writes the golden-signal cases under tests/golden/ for the adverb effects.

Where the expected numbers come from is said per case, in its SOURCE.md:
- "hand": worked by hand from docs/effects.md (the derivation is in SOURCE.md, the numbers are
  literal below);
- "thesis": the thesis's worked examples (figure 9.5, 9.6, table 10.1), computed with the
  reference and checked against the thesis's stated facts;
- "reference": effects.py, a NumPy implementation written from docs/effects.md, not from the Rust
  plugins;
- "identity": parameters that must return the input, so expected = input;
- "error": the case passes when the stage fails with the given message.

    python3 tests/reference/make_golden.py           # (re)write the cases
    python3 tests/reference/make_golden.py --check   # fail if the committed cases differ (numbers to 1e-9)
"""

import filecmp
import shutil
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np

import effects as ref

ROOT = Path(__file__).resolve().parents[2]
MOTIONS = ROOT / "motions"


def robot_facts(name):
    """A bundled robot's home, limits and mirror pairs, read from its files here: a servo-board
    profile's own lists, or a robot file's `[home]` (0 elsewhere), its URDF's limits in degrees
    narrowed by the file's `min`/`max`, and its `mirror`; and the folder of its own motions."""
    text = tomllib.loads((MOTIONS / "robots" / f"{name}.toml").read_text())
    if "urdf" not in text:
        home = {j["name"]: text["home"][j["slot"]] for j in text["joints"]}
        limits = {j["name"]: (j["min"], j["max"]) for j in text["joints"]}
        return dict(home=home, limits=limits, mirror=text.get("mirror", []), motions=MOTIONS)
    import math
    import xml.etree.ElementTree as ET
    urdf = ET.parse(MOTIONS / "robots" / text["urdf"]).getroot()
    limits = {}
    for joint in urdf.iter("joint"):
        limit = joint.find("limit")
        if joint.get("name") in text["servo"] and limit is not None:
            servo = text["servo"][joint.get("name")]
            lo = math.degrees(float(limit.get("lower")))
            hi = math.degrees(float(limit.get("upper")))
            limits[joint.get("name")] = (servo.get("min", lo), servo.get("max", hi))
    home = {n: float(text.get("home", {}).get(n, 0.0)) for n in limits}
    return dict(home=home, limits=limits, mirror=text.get("mirror", []),
                motions=MOTIONS / "robots" / text["motions"])


ROBOTS = {name: robot_facts(name) for name in ("khr1", "poppy-humanoid")}
HOME = ROBOTS["khr1"]["home"]


def motion(rate, **channels):
    names = list(channels)
    data = np.array([channels[n] for n in names], dtype=float).reshape(len(names), -1 if names else 0)
    return {"rate_hz": float(rate), "names": names, "data": data, "speed": None}


def bundled(name, robot="khr1"):
    return ref.read_csv(ROBOTS[robot]["motions"] / f"{name}.csv")


def posture(name, robot="khr1"):
    p = ref.read_csv(ROBOTS[robot]["motions"] / "postures" / f"{name}.csv")
    return {n: p["data"][i, 0] for i, n in enumerate(p["names"])}


def run_reference(m, stages, robot):
    facts = ROBOTS[robot or "khr1"]
    for effect, params in stages:
        params = dict(params)
        if effect == "posture" and params.get("posture"):
            offsets = posture(params.pop("posture"), robot or "khr1")
            params["offsets"] = ref.posture_offsets(m["names"], offsets, facts["home"])
        params.pop("posture", None)
        if effect == "mirror":
            params.update(pairs=facts["mirror"], home=facts["home"])
        m = ref.EFFECTS[effect](m, **params)
    if robot:
        data = m["data"].copy()
        for i, n in enumerate(m["names"]):
            if n in facts["limits"]:
                data[i] = np.clip(data[i], *facts["limits"][n])
        m = {**m, "data": data}
    return m


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating)):
        return repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)
    if isinstance(v, str):
        return '"' + v + '"'
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


CASES = []


def case(effect, name, source_kind, why, m, stages, expected=None, tolerance=1e-4, robot=None, error=None):
    CASES.append(dict(effect=effect, name=name, kind=source_kind, why=why, input=m, stages=stages,
                      expected=expected, tolerance=tolerance, robot=robot, error=error))


def write_case(c, out):
    d = out / c["effect"] / c["name"]
    d.mkdir(parents=True)
    ref.write_csv(c["input"], d / "input.csv")
    lines = [f'# {c["effect"]} / {c["name"]}: written by tests/reference/make_golden.py', f'tolerance = {c["tolerance"]!r}']
    if c["robot"]:
        lines.append(f'robot = "{c["robot"]}"')
    if c["error"]:
        lines.append(f'expect_error = "{c["error"]}"')
    for effect, params in c["stages"]:
        lines += ["", "[[stage]]", f'effect = "{effect}"']
        if params:
            lines.append("params = { " + ", ".join(f"{k} = {toml_value(v)}" for k, v in params.items()) + " }")
    (d / "chain.toml").write_text("\n".join(lines) + "\n")
    where = {
        "hand": "Worked by hand from docs/effects.md; the derivation is below and the numbers are literal in tests/reference/make_golden.py.",
        "thesis": "The thesis's worked example, computed by tests/reference/effects.py (NumPy, written from docs/effects.md, not from the Rust plugin); the thesis's stated facts are checked there too.",
        "reference": "Computed by tests/reference/effects.py: a NumPy (float64) implementation written from docs/effects.md, independent of the Rust plugin.",
        "identity": "These parameters must return the input unchanged (docs/effects.md), so expected.csv is the input.",
        "error": "docs/effects.md says these parameters are an error; the case passes when the stage fails with that message.",
    }[c["kind"]]
    (d / "SOURCE.md").write_text(f'# {c["effect"]} / {c["name"]}\n{c["why"]}\n\nWhere the expected numbers come from: {where}\n')
    if c["error"]:
        return
    if c["kind"] == "identity":
        expected = c["input"]
    elif c["expected"] is not None:
        expected = c["expected"]
    else:
        expected = run_reference(c["input"], c["stages"], c["robot"])
    ref.write_csv(expected, d / "expected.csv")


def with_data(m, data, **kw):
    return {**m, "data": np.array(data, dtype=float).reshape(len(m["names"]), -1), **kw}


# ------------------------------------------------------------------------------ kb-interp
Y = motion(20, y=[10, 20, 15, 25])
case("kb-interp", "identity-steps-0", "identity", "steps = 0 inserts nothing: every output frame is a keyframe.",
     bundled("wave-right-arm"), [("kb-interp", {"steps": 0})])
case("kb-interp", "hand-two-keys", "hand",
     "P = [0, 10], steps 1. Ends duplicated: T1 = 0.5*(0-0) + 0.5*(10-0) = 5, T2 = 0.5*10 + 0.5*(10-10) = 5.\n"
     "s = 1/2: h1 = h2 = 1/2, h3 = 1/8, h4 = -1/8, so out = 0 + 5 + 5/8 - 5/8 = 5. Output [0, 5, 10].",
     motion(20, a=[0, 10]), [("kb-interp", {"steps": 1})], expected=motion(20, a=[0, 5, 10]))
case("kb-interp", "hand-keyframe-durations", "hand",
     "Keyframes P = [0, 10, 20] lasting 0.2, 0.6, 0.3 s (as a Kondo file's rows do), steps 1. Ends duplicated:\n"
     "segment 0: T1 = 0.5*0 + 0.5*10 = 5, T2 = 0.5*10 + 0.5*10 = 10; s = 1/2: 0/2 + 10/2 + 5/8 - 10/8 = 4.375.\n"
     "segment 1: T1 = 0.5*10 + 0.5*10 = 10, T2 = 0.5*10 + 0.5*0 = 5; s = 1/2: 10/2 + 20/2 + 10/8 - 5/8 = 15.625.\n"
     "Durations: the first keyframe keeps 0.2; the in-between towards keyframe 1 and keyframe 1 last 0.6 each,\n"
     "towards keyframe 2 and keyframe 2 0.3 each: [0.2, 0.6, 0.6, 0.3, 0.3] (the slow row stays slow, twice as long).",
     {**motion(20, a=[0, 10, 20]), "durations": [0.2, 0.6, 0.3]}, [("kb-interp", {"steps": 1})],
     expected={**motion(20, a=[0, 4.375, 10, 15.625, 20]), "durations": [0.2, 0.6, 0.6, 0.3, 0.3]})
sig = motion(20, a=[0, 40, 10, 60, 30])
out = ref.kb_interp(sig["data"][0], 7)
assert len(out) == 33  # thesis figure 9.5: 5 keyframes, steps 7 -> 33 frames
case("kb-interp", "thesis-fig-9-5", "thesis", "Thesis figure 9.5: 5 keyframes with steps 7 give 33 frames.",
     sig, [("kb-interp", {"steps": 7})])
for label, params in [("bias-0", {}), ("bias-minus-5", {"bias": -5.0}), ("bias-plus-5", {"bias": 5.0}),
                      ("tension-minus-0.5", {"tension": -0.5}), ("tension-plus-0.5", {"tension": 0.5})]:
    out = ref.kb_interp(Y["data"][0], 3, **params)
    assert np.allclose(out[[0, 4, 8, 12]], [10, 20, 15, 25])  # table 10.1 keeps the keyframes
    case("kb-interp", f"thesis-table-10-1-{label}", "thesis",
         f"Thesis table 10.1: y = [10, 20, 15, 25], steps 3, {params or 'default TCB'}. The keyframes stay at indices 0, 4, 8, 12; bias +-5 amplifies the curve.",
         Y, [("kb-interp", {"steps": 3, **params})], tolerance=1e-3)
case("kb-interp", "real-wave", "reference", "The bundled wave-right-arm (4 channels, speed bytes) with steps 7, tension 0.3.",
     bundled("wave-right-arm"), [("kb-interp", {"steps": 7, "tension": 0.3})])
case("kb-interp", "real-dance-keep-duration", "reference", "The bundled dance (11 channels) with steps 4, continuity -0.4, bias 0.6, keep_duration (rate x5).",
     bundled("dance"), [("kb-interp", {"steps": 4, "continuity": -0.4, "bias": 0.6, "keep_duration": True})])
case("kb-interp", "edge-zero-frames", "identity", "A motion with no frames is returned unchanged.", motion(20, a=[], b=[]), [("kb-interp", {})])
case("kb-interp", "edge-one-frame", "identity", "A one-frame channel is returned unchanged.", motion(20, a=[42.5]), [("kb-interp", {"steps": 7})])
case("kb-interp", "edge-two-frames", "reference", "Two keyframes: one segment with both ends duplicated.", motion(20, a=[10, 50], b=[90, 80]), [("kb-interp", {"steps": 5})])
case("kb-interp", "edge-constant", "hand", "A constant channel: every tangent is 0 and h1 + h2 = 1, so every output frame is the constant.",
     motion(20, a=[33, 33, 33]), [("kb-interp", {"steps": 2})], expected=motion(20, a=[33] * 7))
case("kb-interp", "edge-largest-params", "reference", "The largest legal parameters: steps 100, tension 1, continuity 1, bias 5 (tension 1 zeroes the tangents).",
     motion(20, a=[0, 30, 10, 20]), [("kb-interp", {"steps": 100, "tension": 1.0, "continuity": 1.0, "bias": 5.0})])
case("kb-interp", "edge-smallest-params", "reference", "The smallest legal parameters: tension -1, continuity -1, bias -5 (steps 0 is the identity case).",
     motion(20, a=[0, 30, 10, 20]), [("kb-interp", {"steps": 1, "tension": -1.0, "continuity": -1.0, "bias": -5.0})], tolerance=1e-3)

# ------------------------------------------------------------------------------ resample
RAMP33 = motion(20, a=list(range(33)), b=[2 * i for i in range(33)])
case("resample", "hand-keyframe-durations", "hand",
     "Keyframes [0, 10, 20, 30, 40] lasting 0.1, 0.5, 0.2, 0.4, 0.3 s, rate 2: frames 0, 2, 4 are read, each with\n"
     "its duration: [0, 20, 40] lasting [0.1, 0.2, 0.3].",
     {**motion(20, a=[0, 10, 20, 30, 40]), "durations": [0.1, 0.5, 0.2, 0.4, 0.3]}, [("resample", {"rate": 2.0})],
     expected={**motion(20, a=[0, 20, 40]), "durations": [0.1, 0.2, 0.3]})
case("resample", "hand-keyframe-durations-slower", "hand",
     "Keyframes [0, 10, 20] lasting 0.1, 0.5, 0.2 s, rate 0.5: positions 0, 0.5, 1, 1.5, 2 read [0, 5, 10, 15, 20];\n"
     "each takes the duration of the frame at or before it: [0.1, 0.1, 0.5, 0.5, 0.2].",
     {**motion(20, a=[0, 10, 20]), "durations": [0.1, 0.5, 0.2]}, [("resample", {"rate": 0.5})],
     expected={**motion(20, a=[0, 5, 10, 15, 20]), "durations": [0.1, 0.1, 0.5, 0.5, 0.2]})
case("resample", "identity-rate-1", "identity", "rate 1 reads every frame.", bundled("wave-right-arm"), [("resample", {"rate": 1.0})])
case("resample", "thesis-fig-9-6", "hand", "Thesis figure 9.6: 33 frames at rate 3 give 11 frames, the input's indices 0, 3, ..., 30 (on a ramp a[i] = i, b[i] = 2i the values are the indices).",
     RAMP33, [("resample", {"rate": 3.0})], expected=motion(20, a=list(range(0, 31, 3)), b=list(range(0, 61, 6))))
case("resample", "hand-keep-last", "hand", "Rate 3 with keep_last on 33 frames: indices 0, 3, ..., 30, then 32 (the final pose) appended.",
     RAMP33, [("resample", {"rate": 3.0, "keep_last": True})], expected=motion(20, a=list(range(0, 31, 3)) + [32], b=list(range(0, 61, 6)) + [64]))
case("resample", "hand-slow-down", "hand", "Rate 0.5 on [0, 10, 30]: positions 0, 0.5, 1, 1.5, 2 -> 0, 5, 10, 20, 30.",
     motion(20, a=[0, 10, 30]), [("resample", {"rate": 0.5})], expected=motion(20, a=[0, 5, 10, 20, 30]))
case("resample", "real-push-ups-0.7", "reference", "The bundled push-ups (10 channels, speed bytes) at rate 0.7.", bundled("push-ups"), [("resample", {"rate": 0.7})])
case("resample", "real-wave-2.5-keep-last", "reference", "kb-interp steps 7 then resample 2.5 with keep_last on wave-right-arm.",
     bundled("wave-right-arm"), [("kb-interp", {"steps": 7}), ("resample", {"rate": 2.5, "keep_last": True})])
case("resample", "edge-zero-frames", "identity", "No frames in, none out.", motion(20, a=[]), [("resample", {"rate": 2.0})])
case("resample", "edge-one-frame", "identity", "One frame: position 0 only.", motion(20, a=[7]), [("resample", {"rate": 3.0})])
case("resample", "edge-two-frames-smallest-rate", "reference", "The smallest rate, 0.2, on two frames: 6 frames.", motion(20, a=[0, 10]), [("resample", {"rate": 0.2})])
case("resample", "edge-largest-rate", "reference", "The largest rate, 5, with keep_last.", RAMP33, [("resample", {"rate": 5.0, "keep_last": True})])
case("resample", "edge-constant", "hand", "A constant channel stays constant at any rate: 4 frames at rate 1.5 -> positions 0, 1.5, 3.",
     motion(20, a=[5, 5, 5, 5]), [("resample", {"rate": 1.5})], expected=motion(20, a=[5, 5, 5]))

# ------------------------------------------------------------------------------ multires
case("multires", "identity-default", "identity", "No gains (all 1) reproduce the input.", bundled("dance"), [("multires", {})])
case("multires", "identity-gains-1", "reference", "All gains 1 reproduce the input, to floating-point rounding (the reference's telescoping sum).",
     bundled("push-ups"), [("multires", {"gains": [1.0, 1.0, 1.0]})])
case("multires", "hand-step-band-0-off", "hand",
     "p = [0, 0, 1, 1], m = 4, fb = 2, clamp. With gains [0] the output is G2 + 0*L0 + L1 = G1.\n"
     "G1[i] = sum_j w[j] p[clamp(i + j)], w = [1/16, 1/4, 3/8, 1/4, 1/16]:\n"
     "i=0: p at -2..2 = 0,0,0,0,1 -> 1/16; i=1: 0,0,0,1,1 -> 5/16; i=2: 0,0,1,1,1 -> 11/16; i=3: 0,1,1,1,1 -> 15/16.\n"
     "The step is smoothed: [0.0625, 0.3125, 0.6875, 0.9375].",
     motion(20, a=[0, 0, 1, 1]), [("multires", {"gains": [0.0]})], expected=motion(20, a=[0.0625, 0.3125, 0.6875, 0.9375]))
case("multires", "step-band-0-off", "reference", "A 16-frame step function with band 0 at gain 0: smoothed.",
     motion(20, a=[0] * 8 + [10] * 8), [("multires", {"gains": [0.0]})])
case("multires", "step-reflect", "reference", "A step with boundary reflect and middle bands raised.",
     motion(20, a=[0] * 5 + [10] * 6), [("multires", {"gains": [0.5, 1.5, 2.0], "boundary": "reflect"})])
case("multires", "real-wave-exaggerate", "reference", "kb-interp steps 7 on wave-right-arm (81 frames, 6 bands), then gains 1, 1.4, 1.4, 1.2: exaggerated.",
     bundled("wave-right-arm"), [("kb-interp", {"steps": 7}), ("multires", {"gains": [1.0, 1.4, 1.4, 1.2]})])
case("multires", "error-too-many-gains", "error", "A 4-frame motion has 2 bands; 3 gains are an error that says so.",
     motion(20, a=[0, 1, 2, 3]), [("multires", {"gains": [1.0, 1.0, 1.0]})], error="3 gains given, but a 4-frame motion has 2 bands")
case("multires", "edge-zero-frames", "identity", "No frames.", motion(20, a=[]), [("multires", {})])
case("multires", "edge-one-frame", "identity", "One frame: no bands.", motion(20, a=[3]), [("multires", {})])
case("multires", "edge-two-frames", "reference", "Two frames: one band, at gain 0.", motion(20, a=[0, 8]), [("multires", {"gains": [0.0]})])
case("multires", "edge-constant", "hand", "A constant channel: every band is 0, so any gains give the constant.",
     motion(20, a=[12] * 9), [("multires", {"gains": [4.0, 0.0, 4.0]})], expected=motion(20, a=[12] * 9))
case("multires", "edge-largest-gains", "reference", "The largest gain, 4, on every band of a real motion, reflect.",
     bundled("flap-arms"), [("multires", {"gains": [4.0, 4.0, 4.0], "boundary": "reflect"})])

# ------------------------------------------------------------------------------ waveshape
case("waveshape", "identity-default", "identity", "The identity table in transfer mode changes nothing.", bundled("greet"), [("waveshape", {})])
case("waveshape", "identity-mix-0", "identity", "mix 0 keeps the input whatever the table.", bundled("greet"),
     [("waveshape", {"table": [[-1, 0], [1, 0]], "mix": 0.0})])
case("waveshape", "hand-cap", "hand",
     "[0, 50, 100, 60]: lo 0, hi 100, mid 50, half 50. Table [[-0.6,-0.6],[0.6,0.6]] is the identity inside +-0.6 and flat beyond,\n"
     "so normalised -1, 0, 1, 0.2 map to -0.6, 0, 0.6, 0.2: out = 50 + 50*f = 20, 50, 80, 60.",
     motion(20, a=[0, 50, 100, 60]), [("waveshape", {"table": [[-0.6, -0.6], [0.6, 0.6]]})], expected=motion(20, a=[20, 50, 80, 60]))
case("waveshape", "hand-add-ramp", "hand",
     "add mode, table [[0,0],[1,1]] (f(tau) = tau), on [0, 10, 0]: half = 5, tau = 0, 0.5, 1 -> add 0, 2.5, 5: [0, 12.5, 5].",
     motion(20, a=[0, 10, 0]), [("waveshape", {"mode": "add", "table": [[0, 0], [1, 1]]})], expected=motion(20, a=[0, 12.5, 5]))
case("waveshape", "hand-gain-half-mix", "hand",
     "gain mode, table [[0,1],[1,1]] (f = 1, doubling the excursion), mix 0.5, on [0, 30, 60]: mean 30, shaped = 30 + 2(p - 30) = -30, 30, 90;\n"
     "out = p + 0.5 (shaped - p) = -15, 30, 75.",
     motion(20, a=[0, 30, 60]), [("waveshape", {"mode": "gain", "table": [[0, 1], [1, 1]], "mix": 0.5})], expected=motion(20, a=[-15, 30, 75]))
case("waveshape", "real-transfer-s-curve", "reference", "An S-curve transfer table on flap-arms: exaggerates the middle of the range.",
     bundled("flap-arms"), [("waveshape", {"table": [[-1, -1], [-0.3, -0.6], [0.3, 0.6], [1, 1]]})])
case("waveshape", "preset-sine-add", "reference", "The sine preset (2 cycles, amplitude 0.3) added over time, after kb-interp: an undulation.",
     bundled("wave-right-arm"), [("kb-interp", {"steps": 4}), ("waveshape", {"mode": "add", "preset": "sine", "cycles": 2.0, "amplitude": 0.3})])
case("waveshape", "preset-bell-gain", "reference", "The bell preset (centre 0.7, width 0.1, amplitude 1) as a time-varying gain: a burst of range late in the motion.",
     bundled("dance"), [("kb-interp", {"steps": 3}), ("waveshape", {"mode": "gain", "preset": "bell", "center": 0.7, "width": 0.1, "amplitude": 1.0})])
case("waveshape", "edge-extreme-presets", "reference", "The preset extremes: a sine of 50 cycles at amplitude -2 added, on a real motion.",
     bundled("shake-head"), [("kb-interp", {"steps": 9}), ("waveshape", {"mode": "add", "preset": "sine", "cycles": 50.0, "amplitude": -2.0})])
SINE_PER_SECOND = [("kb-interp", {"steps": 9, "keep_duration": True}),
                   ("waveshape", {"mode": "add", "preset": "sine", "amplitude": 0.2, "cycles_per_second": 2.0,
                                  "channels": "right_shoulder_flexion,right_elbow"})]
case("waveshape", "preset-sine-per-second-one-joint", "reference",
     "The sine preset at 2 cycles per second (the same tremor whatever the motion's length) added to the right arm's joints only:\n"
     "the motion lasts (n-1)/rate seconds, so cycles = 2 x that; the other channels are unchanged. wave-right-arm is first\n"
     "interpolated to 40 Hz (kb-interp, steps 9, keep_duration), 20 samples a cycle: at its own 4 Hz every sample of a 2 Hz\n"
     "sine is a zero crossing and the tremor would never show (here it moves the arm by up to 11.4 degrees).",
     bundled("wave-right-arm"), SINE_PER_SECOND)
# The case must show the tremor it is about: the sine moves the arm by degrees, not hundredths.
_interpolated = run_reference(bundled("wave-right-arm"), SINE_PER_SECOND[:1], None)
_tremor = np.abs(run_reference(bundled("wave-right-arm"), SINE_PER_SECOND, None)["data"] - _interpolated["data"]).max()
assert _tremor > 5.0, f"the 2 Hz tremor moves the arm by only {_tremor} degrees"
case("waveshape", "edge-zero-frames", "identity", "No frames.", motion(20, a=[]), [("waveshape", {"mode": "add"})])
case("waveshape", "edge-one-frame-add", "hand", "One frame: lo = hi, half = 0, so add contributes 0: unchanged.", motion(20, a=[9]),
     [("waveshape", {"mode": "add", "table": [[0, 3], [1, 3]]})], expected=motion(20, a=[9]))
case("waveshape", "edge-two-frames", "reference", "Two frames through a steep transfer table.", motion(20, a=[10, 20]), [("waveshape", {"table": [[-1, -2], [1, 2]]})])
case("waveshape", "edge-constant", "identity", "A constant channel (half = 0) is returned unchanged in transfer mode.", motion(20, a=[4, 4, 4]),
     [("waveshape", {"table": [[-1, 1], [1, -1]]})])

# ------------------------------------------------------------------------------ posture
case("posture", "identity-weight-0", "identity", "weight 0 adds nothing.", bundled("greet"), [("posture", {"offsets": [10.0, 10.0, 10.0, 10.0], "weight": 0.0})])
case("posture", "identity-no-offsets", "identity", "No offsets: unchanged.", bundled("greet"), [("posture", {})])
case("posture", "hand-offsets", "hand", "offsets [10, -5], weight 0.5: +5 on every frame of a, -2.5 on b.",
     motion(20, a=[0, 1], b=[100, 90]), [("posture", {"offsets": [10.0, -5.0], "weight": 0.5})], expected=motion(20, a=[5, 6], b=[97.5, 87.5]))
case("posture", "real-tired", "reference",
     "The tired posture on dance: offsets = motions/postures/tired.csv - the KHR-1 home (motions/robots/khr1.toml) per joint, read by the reference script itself; then the joint limits.",
     bundled("dance"), [("posture", {"posture": "tired", "weight": 0.8})], robot="khr1")
case("posture", "real-energetic", "reference", "The energetic posture at full weight on push-ups, then the joint limits.",
     bundled("push-ups"), [("posture", {"posture": "energetic"})], robot="khr1")
case("posture", "error-wrong-count", "error", "One offset per channel: 1 offset for 2 channels is an error.",
     motion(20, a=[0], b=[0]), [("posture", {"offsets": [1.0]})], error="1 offsets given for 2 channels")
case("posture", "edge-zero-frames", "identity", "No frames.", motion(20, a=[]), [("posture", {"offsets": [5.0]})])
case("posture", "edge-one-frame", "hand", "One frame [10], offset 4, weight 0.25: [11].", motion(20, a=[10]),
     [("posture", {"offsets": [4.0], "weight": 0.25})], expected=motion(20, a=[11]))
case("posture", "edge-largest-offsets", "hand", "The largest offsets, +-180, at weight 1.", motion(20, a=[0, 0], b=[0, 0]),
     [("posture", {"offsets": [180.0, -180.0]})], expected=motion(20, a=[180, 180], b=[-180, -180]))

# ----------------------------------------------------------------------------- mirror
# The KHR-1's pairs (motions/robots/khr1.toml) all map right = 180 - left; the neck reflects
# onto itself the same way.
wave = bundled("wave-right-arm")
case("mirror", "hand-wave-swap", "hand",
     "The right-arm wave swapped: the host adds the left arm's channels at home (5, 0, 90), then every "
     "left channel = 180 - the right one's keyframe (175, 170, 165 -> 5, 10, 15; 180, 120, 70 -> 0, "
     "60, 110; 90, 60, 20 -> 90, 120, 160), the right arm = 180 - the left's home (175, 180, 90), "
     "the neck 180 - neck (90, 80, 85 -> 90, 100, 95). The speed bytes stay.",
     wave, [("mirror", {})], robot="khr1",
     expected={**wave,
               "names": wave["names"] + ["left_shoulder_rotation", "left_shoulder_flexion", "left_elbow"],
               "data": np.array([
                   [175] * 11,
                   [180] * 11,
                   [90] * 11,
                   [90, 90, 100, 100, 100, 100, 100, 100, 95, 90, 90],
                   [5, 10, 15, 15, 15, 15, 15, 15, 15, 10, 5],
                   [0, 60, 110, 110, 110, 110, 110, 110, 110, 60, 0],
                   [90, 90, 120, 160, 120, 160, 120, 160, 120, 90, 90],
               ], dtype=float)})
case("mirror", "hand-left-to-right", "hand",
     "left-to-right: the right elbow copies the left, mirrored (180 - 90, 180 - 60 = 90, 120); the "
     "left keeps its own; the neck, on the middle line, is no side's and stays.",
     motion(20, left_elbow=[90, 60], right_elbow=[90, 90], neck=[90, 70]), [("mirror", {"side": "left-to-right"})],
     robot="khr1", expected=motion(20, left_elbow=[90, 60], right_elbow=[90, 120], neck=[90, 70]))
case("mirror", "identity-home", "identity",
     "Mirroring the home pose gives the home pose (the profile is refused otherwise).",
     motion(20, **{n: [v, v] for n, v in HOME.items()}), [("mirror", {})], robot="khr1")
case("mirror", "identity-twice", "identity",
     "Mirroring twice is the identity: both maps are their own inverse (dance has both sides of every pair it moves).",
     bundled("dance"), [("mirror", {}), ("mirror", {})], robot="khr1")
case("mirror", "real-push-ups-swap", "reference", "Push-ups swapped left and right, then the joint limits.",
     bundled("push-ups"), [("mirror", {})], robot="khr1")
case("mirror", "real-dance-right-to-left", "reference",
     "Dance with the left side copying the right, mirrored, then the joint limits.",
     bundled("dance"), [("mirror", {"side": "right-to-left"})], robot="khr1")
case("mirror", "error-no-robot", "error", "Mirroring needs the robot profile's pairs.",
     motion(20, left_elbow=[90]), [("mirror", {})], error="this stage needs a robot profile")

# The Poppy Humanoid (motions/robots/poppy-humanoid.toml): its own motions and postures, its
# home (the shoulders at 85 and -85), its URDF's limits and its mirror pairs (right = -left for
# shoulder_y and the elbows, +left for shoulder_x; head_z onto itself as -x).
greet = bundled("greet", "poppy-humanoid")
case("mirror", "poppy-hand-greet-swap", "hand",
     "The Poppy's greet swapped: the host adds the right arm's partners at home (r_shoulder_x 85, "
     "r_elbow_y 0); then r_shoulder_x = l_shoulder_x's keyframes (85, 25, -35, -65, ...), l_shoulder_x "
     "= r_shoulder_x's home (85), r_elbow_y = -l_elbow_y (0, 10, 20, 30, ...), l_elbow_y = -0, and "
     "head_z = -head_z (0, -5, -10, ...).",
     greet, [("mirror", {})], robot="poppy-humanoid",
     expected={**greet,
               "names": greet["names"] + ["r_shoulder_x", "r_elbow_y"],
               "data": np.array([
                   [85] * 8,
                   [0] * 8,
                   [0, -5, -10, -10, -10, -10, -5, 0],
                   [85, 25, -35, -65, -65, -65, 25, 85],
                   [0, 10, 20, 30, 30, 15, 5, 0],
               ], dtype=float)})
case("mirror", "poppy-real-dance-swap", "reference",
     "The Poppy's dance swapped left and right through its mirror pairs, then its joint limits.",
     bundled("dance", "poppy-humanoid"), [("mirror", {})], robot="poppy-humanoid")
case("posture", "poppy-real-tired", "reference",
     "The Poppy's tired posture on its bow: offsets = motions/robots/poppy-humanoid/postures/tired.csv "
     "- the Poppy's home (its robot file's [home], 0 elsewhere), read by the reference script itself; "
     "then its URDF's limits.",
     bundled("bow", "poppy-humanoid"), [("posture", {"posture": "tired", "weight": 0.8})],
     robot="poppy-humanoid")

# ------------------------------------------------------------------------------ displace
case("displace", "identity-no-points", "identity", "No points: unchanged.", bundled("bow"), [("displace", {})])
case("displace", "hand-one-bump", "hand",
     "Zero channel of 5 frames, point (2, 4): knots (0,0), (2,4), (4,0). Natural spline: 2*(2+2)*M1 = 6*((0-4)/2 - (4-0)/2) = -24, M1 = -3.\n"
     "At x = 1: a = b = 1/2, s = 0.5*0 + 0.5*4 + (b^3 - b)*M1*h^2/6 = 2 + (-3/8)(-3)(4)/6 = 2.75; x = 3 by symmetry. Output [0, 2.75, 4, 2.75, 0].",
     motion(20, a=[0, 0, 0, 0, 0]), [("displace", {"points": [[2, 4]]})], expected=motion(20, a=[0, 2.75, 4, 2.75, 0]))
case("displace", "real-bow-two-points", "reference", "Deepen the bow in the hips only: points (8, 12) and (14, -4) after kb-interp steps 3.",
     bundled("bow"), [("kb-interp", {"steps": 3}), ("displace", {"points": [[8, 12], [14, -4]], "channels": "left_hip_flexion,right_hip_flexion"})])
case("displace", "error-point-at-the-end", "error", "A point at frame 0 cannot move: the spline is zero there.",
     motion(20, a=[0, 1, 2]), [("displace", {"points": [[0, 5]]})], error="not strictly inside")
case("displace", "edge-constant-all-channels", "reference", "A constant two-channel motion, all channels displaced.",
     motion(20, a=[50] * 9, b=[10] * 9), [("displace", {"points": [[3, -6], [5, 6]]})])

case("displace", "edge-zero-frames", "identity", "No frames, no points: unchanged.", motion(20, a=[]), [("displace", {})])
case("displace", "edge-one-frame", "identity", "One frame, no points: unchanged.", motion(20, a=[7]), [("displace", {})])
case("displace", "error-point-at-last-frame", "error", "Two frames: a point at frame 1, the last, cannot move (the spline is zero there).",
     motion(20, a=[0, 1]), [("displace", {"points": [[1, 3]]})], error="not strictly inside")
case("displace", "edge-two-frames-fractional-point", "reference", "Two frames with a point between them at frame 0.5: the spline bulges between the ends.",
     motion(20, a=[0, 10]), [("displace", {"points": [[0.5, 3]]})])
case("displace", "edge-largest-delta", "reference", "The largest legal deltas, +-180, at two points of a real motion's hips.",
     bundled("bow"), [("displace", {"points": [[2, 180], [3, -180]], "channels": "left_hip_flexion"})])

# ------------------------------------------------------------------------------ timewarp
case("timewarp", "identity", "identity", "The identity table changes nothing.", bundled("wave-right-arm"), [("timewarp", {})])
case("timewarp", "hand-slow-start", "hand",
     "Table [[0,0],[0.5,0.25],[1,1]] on the ramp [0, 10, 20, 30, 40]: u = 0, .25, .5, .75, 1 -> W = 0, .125, .25, .625, 1\n"
     "-> positions 0, 0.5, 1, 2.5, 4 -> 0, 5, 10, 25, 40.",
     motion(20, a=[0, 10, 20, 30, 40]), [("timewarp", {"table": [[0, 0], [0.5, 0.25], [1, 1]]})], expected=motion(20, a=[0, 5, 10, 25, 40]))
case("timewarp", "real-flap-hurry-end", "reference", "flap-arms (with speed bytes) after kb-interp: linger in the first 60% of the output on the first third of the input, then hurry.",
     bundled("flap-arms"), [("kb-interp", {"steps": 3}), ("timewarp", {"table": [[0, 0], [0.6, 0.33], [1, 1]]})])
case("timewarp", "error-backwards", "error", "A table whose input time decreases runs backwards: an error.",
     motion(20, a=[0, 1, 2]), [("timewarp", {"table": [[0, 0], [0.5, 0.8], [1, 0.6]]})], error="runs backwards")
case("timewarp", "edge-one-frame", "identity", "One frame reads itself.", motion(20, a=[3]), [("timewarp", {"table": [[0, 0.5], [1, 0.5]]})])
case("timewarp", "edge-zero-frames", "identity", "No frames.", motion(20, a=[]), [("timewarp", {})])
case("timewarp", "edge-two-frames", "hand", "Two frames [0, 10] with table [[0,0.5],[1,1]]: u = 0, 1 -> W = 0.5, 1 -> positions 0.5, 1 -> [5, 10].",
     motion(20, a=[0, 10]), [("timewarp", {"table": [[0, 0.5], [1, 1]]})], expected=motion(20, a=[5, 10]))
case("timewarp", "edge-hold", "hand", "Table [[0,0.5],[1,0.5]] holds the middle frame: [0, 10, 20] -> [10, 10, 10].",
     motion(20, a=[0, 10, 20]), [("timewarp", {"table": [[0, 0.5], [1, 0.5]]})], expected=motion(20, a=[10, 10, 10]))

# ------------------------------------------------------------------------------ balance
# The joints the balance effect may move on the Poppy (its robot file's [balance] joints, in that
# order), each at its home angle 0: the host adds those the motion lacks before the plugin runs.
POPPY_BALANCE_JOINTS = ["l_hip_x", "l_hip_y", "l_knee_y", "l_ankle_y", "r_hip_x", "r_hip_y",
                        "r_knee_y", "r_ankle_y", "abs_y", "abs_x", "bust_y", "bust_x"]
greet = bundled("greet", "poppy-humanoid")
greet_standing = {**greet, "names": greet["names"] + POPPY_BALANCE_JOINTS,
                  "data": np.vstack([greet["data"], np.zeros((12, greet["data"].shape[1]))])}
case("balance", "identity-balanced-greet", "identity",
     "The Poppy's greet, with the twelve joints the effect may move at home (0), keeps its centre "
     "of mass and zero-moment point at least 3.8 cm inside its soles on every frame "
     "(tests/reference/balance_pin.py's table says so for the greet), more than the 2 cm margin: "
     "nothing moves.",
     greet_standing, [("balance", {})], robot="poppy-humanoid")
case("balance", "edge-khr1-no-masses", "hand",
     "The KHR-1 has no URDF and so no masses: the host fills no model and the effect returns the "
     "motion as it came.",
     bundled("wave-right-arm"), [("balance", {})], robot="khr1", expected=bundled("wave-right-arm"))


def generate(out):
    for c in CASES:
        write_case(c, out)


def same_numbers(a, b):
    """Two files alike but for numbers that differ in the last places (NumPy's summation order
    and BLAS kernels differ from machine to machine): each word equal, or both numbers within
    1e-9 relative."""
    wa, wb = a.read_text().replace(",", " ").split(), b.read_text().replace(",", " ").split()
    if len(wa) != len(wb):
        return False
    for x, y in zip(wa, wb):
        if x == y:
            continue
        try:
            fx, fy = float(x), float(y)
        except ValueError:
            return False
        if abs(fx - fy) > 1e-9 * max(1.0, abs(fx), abs(fy)):
            return False
    return True


def main():
    golden = ROOT / "tests" / "golden"
    effects_here = sorted({c["effect"] for c in CASES})
    if "--check" in sys.argv:
        with tempfile.TemporaryDirectory() as tmp:
            generate(Path(tmp))
            bad = []
            for effect in effects_here:
                cmp = filecmp.dircmp(Path(tmp) / effect, golden / effect)
                stack = [cmp]
                while stack:
                    d = stack.pop()
                    bad += [f"{d.right}/{f}" for f in d.left_only + d.right_only]
                    bad += [f"{d.right}/{f}" for f in d.diff_files
                            if not same_numbers(Path(d.left) / f, Path(d.right) / f)]
                    stack += d.subdirs.values()
            if bad:
                print("golden cases differ from tests/reference/make_golden.py:\n  " + "\n  ".join(bad))
                sys.exit(1)
            print(f"{len(CASES)} golden cases match tests/reference/make_golden.py")
        return
    for effect in effects_here:
        shutil.rmtree(golden / effect, ignore_errors=True)
    generate(golden)
    print(f"wrote {len(CASES)} cases under {golden}")


if __name__ == "__main__":
    main()
