"""The CLI commands whose outputs are kept byte for byte (tests/cli/golden/*.txt).

Each case is a name and the arguments of ``dexkin``, run in a scratch directory with the
examples copied in, so that every path in an output is the same on any machine.  A case's golden
file holds its exit code, stdout, stderr and the bytes of every file it wrote (text files only;
npz files by their arrays' values, printed with ``repr``).  ``python tests/cli/golden_cases.py
--update`` rewrites the golden files (do it only for a change meant to change an output, and say
so in the commit).  tests/cli/test_golden_outputs.py diffs them.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent / "golden"

_SCENARIOS = ("paper_section3", "classic_point_contacts", "four_finger_ellipsoid",
              "three_finger_sphere", "hand_three_finger_sphere", "hand_three_finger_rolling",
              "hand_four_finger_cylinder", "hand_four_finger_ellipsoid", "plan_flat_finger",
              "hand_three_finger_egg", "hand_three_finger_box", "hand_allegro_like_cylinder",
              "hand_leap_like_cylinder", "hand_shadow_like_ellipsoid",
              "compliance_three_finger_sphere")

CASES: dict[str, list[str]] = {}
for _s in _SCENARIOS:
    CASES[f"analyze_{_s}"] = ["analyze", f"examples/{_s}.yaml"]
    CASES[f"analyze_{_s}_json"] = ["analyze", f"examples/{_s}.yaml", "--json"]
CASES.update({
    "analyze_exact_cone": ["analyze", "examples/paper_section3.yaml", "--cone", "exact",
                           "--edges", "16"],
    "analyze_controllability": ["analyze", "examples/paper_section3.yaml", "--controllability"],
    "analyze_controllability_eq26": ["analyze", "examples/paper_section3.yaml",
                                     "--controllability", "--depth", "2", "--system", "eq26"],
    "analyze_rank_tol": ["analyze", "examples/paper_section3.yaml", "--rank-tol", "1e-6"],
    "analyze_missing": ["analyze", "nope.yaml"],
    "solve_twist": ["solve", "examples/paper_section3.yaml", "--object-twist", "0,1,0,0,0,-1"],
    "solve_twist_json": ["solve", "examples/paper_section3.yaml", "--object-twist",
                         "0,-1,0,0,0,1", "--json"],
    "solve_twist_rates": ["solve", "examples/paper_section3.yaml", "--object-twist",
                          "0,1,0,0,0,-1", "--contact-rates", "0,0,0,0.1"],
    "solve_joints": ["solve", "examples/paper_section3.yaml", "--joint-velocities",
                     "0,0,0,0,0,0,0.5,-0.866,0,0,0,0"],
    "solve_rates_point": ["solve", "examples/classic_point_contacts.yaml", "--contact-rates",
                          "1,2,3,4,5"],
    "solve_bad_twist": ["solve", "examples/paper_section3.yaml", "--object-twist", "1,x,3,4,5,6"],
    "solve_hand": ["solve", "examples/hand_three_finger_sphere.yaml", "--object-twist",
                   "0,0,0.01,0,0,0.1"],
    "simulate_csv": ["simulate", "examples/paper_section3.yaml", "--object-twist",
                     "0,1,0,0,0,-1", "--duration", "0.5", "--steps", "10", "--out", "roll.csv",
                     "--no-progress"],
    "simulate_npz_json": ["simulate", "examples/paper_section3.yaml", "--object-twist",
                          "0,1,0,0,0,-1", "--duration", "0.5", "--steps", "5", "--out",
                          "roll.npz", "--json", "--no-progress"],
    "simulate_hand_json": ["simulate", "examples/hand_three_finger_sphere.yaml",
                           "--object-twist", "0,0,0.01,0,0,0.1", "--duration", "0.2",
                           "--steps", "4", "--out", "hand.json", "--no-progress"],
    "optimize_eps": ["optimize-grasp", "examples/four_finger_ellipsoid.yaml", "--measure", "eps",
                     "--steps", "5", "--out", "improved.yaml"],
    "optimize_eps_json": ["optimize-grasp", "examples/paper_section3.yaml", "--measure", "eps",
                          "--steps", "3", "--out", "better.yaml", "--json"],
    "plan_three_finger": ["plan", "examples/hand_three_finger_rolling.yaml", "--goal",
                          "examples/goals/three_finger_rolling.yaml", "--out", "plan.json",
                          "--no-progress"],
    "plan_flat_finger": ["plan", "examples/plan_flat_finger.yaml", "--goal",
                         "examples/goals/plan_flat_finger.yaml", "--out", "plan.json",
                         "--no-progress"],
    "sweep_small": ["sweep", "examples/hand_three_finger_sphere.yaml", "--samples", "24",
                    "--chunk-size", "10", "--out", "sweep_out", "--scheduler", "inprocess",
                    "--no-progress", "--json"],
    "simulate_roll_egg_mesh": ["simulate", "examples/roll_egg_two_tips.yaml", "--object-twist",
                               "0,0,0,0,1,0", "--duration", "1", "--steps", "20", "--out",
                               "roll.csv", "--no-progress"],
    "analyze_compliance_preload": ["analyze",
                                   "examples/compliance_preload_three_finger_sphere.yaml"],
    "analyze_compliance_preload_response": [
        "analyze", "examples/compliance_preload_response_three_finger_sphere.yaml"],
    "grasp_cache_small": ["grasp-cache", "examples/hand_three_finger_sphere.yaml", "--count", "3",
                          "--out", "grasps.npz", "--no-progress"],
})


def _npz_text(data: bytes) -> str:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return "\n".join(f"{k}: {z[k].dtype} {z[k].shape} {z[k].tolist()!r}"
                         for k in sorted(z.files))


def _files_text(work: Path, before: set[Path]) -> str:
    parts = []
    for p in sorted(q for q in work.rglob("*") if q.is_file() and q not in before):
        rel = p.relative_to(work).as_posix()
        data = p.read_bytes()
        if zipfile.is_zipfile(io.BytesIO(data)) and p.suffix == ".npz":
            body = _npz_text(data)
        else:
            try:
                body = data.decode()
            except UnicodeDecodeError:
                body = f"<{len(data)} binary bytes>"
        if rel.endswith("manifest.json"):  # holds timings and the package version
            body = "<manifest>"
        parts.append(f"--- file {rel}\n{body}")
    return "\n".join(parts)


def run_case(name: str, scratch: Path) -> str:
    """The text kept for case ``name`` (run in a fresh directory under ``scratch``)."""
    work = scratch / name
    work.mkdir(parents=True)
    shutil.copytree(ROOT / "examples", work / "examples")
    shutil.copytree(ROOT / "src" / "dexkin" / "data", work / "src" / "dexkin" / "data")
    before = {q for q in work.rglob("*") if q.is_file()}
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1", TERM="dumb", PYTHONHASHSEED="0",
               OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-m", "dexkin", *CASES[name]], cwd=work, env=env,
                          capture_output=True, text=True, timeout=600)
    text = (f"$ dexkin {' '.join(CASES[name])}\nexit {proc.returncode}\n--- stdout\n"
            f"{proc.stdout}--- stderr\n{proc.stderr}{_files_text(work, before)}\n")
    text = text.replace(str(work), "<work>")
    return re.sub(r'(planning_time_s\\?": )[0-9.e+-]+', r"\1<seconds>", text)


def read_golden(path: Path) -> str:
    """A golden file's text, line endings as written (a CSV output has ``\\r\\n``)."""
    with open(path, encoding="utf-8", newline="") as f:
        return f.read()


def write_golden(path: Path, text: str) -> None:
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write(text)


def main(argv: list[str]) -> int:
    import tempfile
    update = "--update" in argv
    names = [a for a in argv if not a.startswith("--")] or list(CASES)
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            got = run_case(name, Path(tmp))
            path = GOLDEN / f"{name}.txt"
            if update:
                GOLDEN.mkdir(exist_ok=True)
                write_golden(path, got)
            elif not path.exists() or read_golden(path) != got:
                bad += 1
                print(f"DIFFERS: {name}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
