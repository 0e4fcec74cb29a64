#!/usr/bin/env python3
"""Time cantools decoding and encoding the frames of benches/codec.rs (dbc/hillsim.dbc).

Prints ns per decode and per encode for each message, best of several repeats of a timed loop
(timeit), with cantools' defaults (decode: choices decoded, scaling; encode: strict range
checks, scaling). Compare with `cargo bench --bench codec`.

Usage: scripts/bench-codec-cantools.py [--dbc dbc/hillsim.dbc] [--number N] [--repeat R]
"""

import argparse
import os
import timeit

import cantools

# The same frames and values as benches/codec.rs.
FRAMES = [
    ("EngineTorque", "D204000000000007", {"EngineTorque": 123.4, "EngTrqCounter": 7}),
    ("BrakePressure", "2602000000000003", {"RearBrakePressure": 5.5, "BrkPrsCounter": 3}),
    ("PlantCommand", "0101040000000000", {"Command": 1, "SlopeDeg": 10.25}),
    ("WheelSpeeds", "410142010000FFFF",
     {"WheelSpeedFL": 3.21, "WheelSpeedFR": 3.22, "WheelSpeedRL": 0.0, "WheelSpeedRR": -0.01}),
    ("BodyMotion", "87D612002EFBF401",
     {"BodyDisplacement": 12.34567, "BodyVelocity": -1.234, "BodyAcceleration": 0.5}),
    ("PlantState", "123CF6D204050000",
     {"Phase": 2, "RearAxleMode": 1, "RearTyreForce": -5000, "DriveResistanceTorque": 1234,
      "AdhesionExceeded": 1, "TorqueTimeout": 0, "BrakeTimeout": 1, "Stuck": 0}),
    ("PlantClock", "40E201000300FFFF", {"SimTime": 123456, "TickOverruns": 3, "FramesDropped": 65535}),
]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dbc", default=os.path.join(here, "..", "dbc", "hillsim.dbc"))
    ap.add_argument("--number", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    db = cantools.database.load_file(args.dbc)
    print(f"cantools {cantools.__version__}, best of {args.repeat} x {args.number} calls")
    print(f"{'message':<15} {'decode ns':>10} {'decode, no choices':>19} {'encode ns':>10}")
    for name, hexdata, values in FRAMES:
        msg = db.get_message_by_name(name)
        data = bytes.fromhex(hexdata)
        if msg.encode(values) != data:
            raise SystemExit(f"{name}: cantools encodes {msg.encode(values).hex()}, expected {hexdata}")
        dec = min(timeit.repeat(lambda: msg.decode(data), number=args.number, repeat=args.repeat))
        raw = min(timeit.repeat(lambda: msg.decode(data, decode_choices=False), number=args.number, repeat=args.repeat))
        enc = min(timeit.repeat(lambda: msg.encode(values), number=args.number, repeat=args.repeat))
        ns = lambda t: t / args.number * 1e9  # noqa: E731
        print(f"{name:<15} {ns(dec):>10.0f} {ns(raw):>19.0f} {ns(enc):>10.0f}")


if __name__ == "__main__":
    main()
