"""How the outputs converge with the time step (docs/speed-accuracy.md, "Why the default step is 2 ms").

For the paper soil on Earth and Mars at ω = 10 °/s, runs the scene defaults (relaxation, soil table at every
step's actual pose) at 0.25 (the reference), 0.5, 1, 2 and 4 ms and compares each with the 0.25 ms run:

* peak joint torques (largest relative error over joints, the barely loaded ones against 1 % of their limit):
  of MuJoCo's actuator force (``tau_actuator``) and of the torque the integrated step applied (``tau``);
* the F/T stream (RMS of the force-vector difference on a 10 ms grid, relative to the reference's RMS; the
  larger of force and torque): of MuJoCo's force/torque sensors and of the Newton–Euler reading (``ft``).

Prints a Markdown table; ``--json`` writes the numbers.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STEPS_S = (0.0005, 0.001, 0.002, 0.004)


def main() -> None:
    from twin.commands.bench import Trace, errors
    from twin.robot.sensor import ft_from_sensordata
    from twin.scene import SceneWarning, load_scene
    from twin.sim.loop import simulate

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args()
    rows, raw = [], {}

    def traces(r):
        mj_ft = ft_from_sensordata(r.model, r.sensordata)
        t = r.t
        return (Trace(t, r.soil.force_N, r.tau_actuator, mj_ft, 0.0, [0.0], 0.0),
                Trace(t, r.soil.force_N, r.tau, r.ft, 0.0, [0.0], 0.0))

    for name in ("paper-earth", "paper-mars"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SceneWarning)
            base = load_scene(ROOT / "scenes" / f"{name}.toml", ["dig.omega_deg_s=10"])
        ref_mj, ref_int = traces(simulate(base.replace(sim={"timestep_s": 0.00025})))
        for dt in STEPS_S:
            mj, integ = traces(simulate(base.replace(sim={"timestep_s": dt})))
            e_mj, e_int = errors(ref_mj, mj), errors(ref_int, integ)
            raw[f"{name} {dt}"] = {"mujoco": e_mj, "integrated": e_int}
            rows.append(f"| {name} | {dt * 1e3:g} | {e_mj[1]:.2e} | {e_int[1]:.2e} | {e_mj[2]:.2e} | {e_int[2]:.2e} |")
            print(rows[-1], file=sys.stderr, flush=True)
    text = "\n".join(["| scene (ω = 10 °/s) | step (ms) | peak torques: actuator force | peak torques: integrated "
                      "| F/T RMS: MuJoCo sensors | F/T RMS: Newton–Euler |", "|---|---|---|---|---|---|", *rows]) + "\n"
    print(text)
    if a.json:
        a.json.write_text(json.dumps(raw, indent=1))


if __name__ == "__main__":
    main()
