"""Decodes the ROS 2 samples tests/ros2.rs heard off the wire with the message definitions of
ROS 2 distributions (the `rosbags` type stores, built from each distribution's .msg files), and
checks every field against what the test decoded, then that re-encoding gives the same bytes.

    python3 tests/ros2_decode.py SAMPLES_DIR
"""

import json
import sys
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore

DISTRIBUTIONS = {
    "foxy": Stores.ROS2_FOXY,
    "galactic": Stores.ROS2_GALACTIC,
    "humble": Stores.ROS2_HUMBLE,
    "iron": Stores.ROS2_IRON,
    "jazzy": Stores.ROS2_JAZZY,
    "kilted": Stores.ROS2_KILTED,
    "lyrical": Stores.ROS2_LYRICAL,
}


def plain(v):
    """A decoded rosbags message as plain Python values, to compare with the test's JSON."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if hasattr(v, "__dataclass_fields__"):
        # Fields only: constants (OK, WARN, …) are upper case in every .msg file.
        fields = [k for k in v.__dataclass_fields__ if k != "__msgtype__" and not k.isupper()]
        return {k: plain(getattr(v, k)) for k in fields}
    if isinstance(v, list):
        return [plain(x) for x in v]
    return v


def differences(want, got, path=""):
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(want) != set(got):
            return [f"{path}: fields {sorted(want) if isinstance(want, dict) else want} vs {sorted(got) if isinstance(got, dict) else got}"]
        return [d for k in want for d in differences(want[k], got[k], f"{path}.{k}")]
    if isinstance(want, list):
        if not isinstance(got, list) or len(want) != len(got):
            return [f"{path}: {len(want)} elements vs {got if not isinstance(got, list) else len(got)}"]
        return [d for i, (a, b) in enumerate(zip(want, got)) for d in differences(a, b, f"{path}[{i}]")]
    if isinstance(want, bool) or isinstance(got, bool):
        return [] if bool(want) == bool(got) else [f"{path}: {want!r} vs {got!r}"]
    return [] if want == got else [f"{path}: {want!r} vs {got!r}"]


def main(folder):
    samples = sorted(Path(folder).glob("*.cdr"))
    if not samples:
        sys.exit(f"{folder}: no samples (run tests/ros2.rs with PLANNER_ROS2_SAMPLES={folder})")
    failed = False
    for distro, store in DISTRIBUTIONS.items():
        ts = get_typestore(store)
        for cdr in samples:
            pkg, name = cdr.stem.split("__")
            msgtype = f"{pkg}/msg/{name}"
            data = cdr.read_bytes()
            want = json.loads(cdr.with_suffix(".json").read_text())
            try:
                msg = ts.deserialize_cdr(data, msgtype)
                problems = differences(want, plain(msg))
                if ts.serialize_cdr(msg, msgtype) != data:
                    problems.append("re-encoded bytes differ")
            except Exception as e:  # a layout that does not decode at all
                problems = [f"does not decode: {e}"]
            print(f"{distro:7} {msgtype:36} {len(data):6} B  {'ok' if not problems else 'FAILED'}")
            for p in problems[:5]:
                print(f"        {p}")
            failed |= bool(problems)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "target/ros2-samples")
