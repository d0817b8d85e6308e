#!/usr/bin/env bash
# `armsim robot init` + `armsim run` on published arms from the example-robot-data PyPI package, on both
# engines, and a table of the results (README, "Adding your robot in two commands"). Nothing of the
# package is committed: it is installed into a scratch venv. With pybullet in the same venv, its
# xArm6 with gripper (a revolute gripper drive whose five knuckles and fingers mimic it) runs too.
#   python3 -m venv /tmp/erd && /tmp/erd/bin/pip install example-robot-data [pybullet]
#   scripts/robot_zoo.sh /tmp/erd [OUT]        (release build of armsim first)
#   ZOO_ONLY="xarm6_with_gripper" scripts/robot_zoo.sh /tmp/erd   (a subset; the table skips the rest)
set -euo pipefail
venv=${1:?usage: robot_zoo.sh VENV [OUT]}
out=${2:-/tmp/zoo}
armsim=${ARMSIM:-target/release/armsim}
pkg=$(ls -d "$venv"/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data)
robots="$pkg/robots"
mkdir -p "$out"
urdfs=""
for u in ur_description/urdf/ur5_robot.urdf ur_description/urdf/ur10_robot.urdf \
         panda_description/urdf/panda.urdf kinova_description/robots/kinova.urdf \
         z1_description/urdf/z1.urdf so_arm_description/urdf/so100.urdf \
         xarm_description/urdf/xarm7.urdf; do
  urdfs="$urdfs $robots/$u"
done
bullet=$(ls -d "$venv"/lib/python3*/site-packages/pybullet_data 2>/dev/null || true)
if [ -n "$bullet" ]; then urdfs="$urdfs $bullet/xarm/xarm6_with_gripper.urdf"; fi
for urdf in $urdfs; do
  name=$(basename "$urdf" .urdf)
  if [ -n "${ZOO_ONLY:-}" ] && ! [[ " $ZOO_ONLY " == *" $name "* ]]; then continue; fi
  rm -rf "$out/$name" "$out/run_$name" "$out/run_${name}_featherstone"
  "$armsim" robot init "$urdf" --package-path "example-robot-data=$pkg" --out "$out/$name" \
    > "$out/$name.init.log" 2>&1
  "$armsim" robot check "$out/$name" > "$out/$name.check.log" 2>&1
  /usr/bin/time -f "%e" -o "$out/$name.rapier.time" \
    "$armsim" run "$out/$name/experiment.toml" --out "$out/run_$name" > "$out/$name.rapier.log" 2>&1
  sed 's/^video = true/video = false/' "$out/$name/experiment.toml" > "$out/$name/experiment_featherstone.toml"
  /usr/bin/time -f "%e" -o "$out/$name.featherstone.time" \
    "$armsim" run "$out/$name/experiment_featherstone.toml" --engine featherstone \
    --out "$out/run_${name}_featherstone" > "$out/$name.featherstone.log" 2>&1
  echo "$name done"
done
python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
rows = []
for name in ["ur5_robot", "ur10_robot", "panda", "kinova", "z1", "so100", "xarm7", "xarm6_with_gripper"]:
    for eng in ["rapier", "featherstone"]:
        d = f"{out}/run_{name}" + ("" if eng == "rapier" else "_featherstone")
        if not os.path.exists(f"{d}/summary.json"):
            continue
        s = json.load(open(f"{d}/summary.json"))
        wall = open(f"{out}/{name}.{eng}.time").read().strip()
        worst = max(j["drive"]["peak_motor_torque"] for j in s["joints"])
        acc = min(j["network"]["accuracy"]["accuracy"] for j in s["joints"] if j["network"])
        ratios, dead, unsettled = [], [], {"none": 0, "nn": 0, "nn_fuzzy": 0}
        for j in s["joints"]:
            for sense in ["pos", "neg"]:
                none = j["e_ss_deg"]["none"][sense][-1]
                nn = j["e_ss_deg"]["nn"][sense][-1]
                fz = j["e_ss_deg"]["nn_fuzzy"][sense][-1]
                ok = all(j["settled"][m][sense][-1] for m in ["none", "nn", "nn_fuzzy"])
                if none is None: continue
                for m in ["none", "nn", "nn_fuzzy"]:
                    if not j["settled"][m][sense][-1]: unsettled[m] += 1
                if j["friction_variation"] == 1.0:
                    if ok and nn != 0: ratios.append(abs(none / nn))
                else:
                    # The fuzzy steps shrink to nothing at the dead band's edge (0.05°): reached
                    # where |e_ss| is within 0.2% of it, settled.
                    dead.append(abs(fz) <= 0.0501 and j["settled"]["nn_fuzzy"][sense][-1])
        import re
        loads = [float(x) for x in re.findall(r"worst gravity load ([0-9.]+) N·m",
                                               open(f"{out}/{name}/actuators.toml").read())]
        def mean_ess(mode):
            v = [abs(j["e_ss_deg"][mode][sn][-1]) for j in s["joints"] for sn in ["pos", "neg"]
                 if j["e_ss_deg"][mode][sn][-1] is not None]
            return sum(v) / len(v)
        ess = "/".join(f"{mean_ess(m):.3f}" for m in ["none", "nn", "nn_fuzzy"])
        rows.append((name, eng, len(s["joints"]), acc, min(ratios) if ratios else float("nan"),
                     all(dead), unsettled, s["loop_wall_time_s"], wall, max(loads), ess))
print("| robot | engine | DOF | worst gravity load [N·m] | worst network accuracy | mean abs(e_ss) none/nn/nn_fuzzy [deg] | min settled e_ss none/nn (nominal joints) | nn_fuzzy at the dead band, abs(e_ss) ≤ 0.0501° (varied joints) | unsettled windows none/nn/nn_fuzzy | loop [s] | wall [s] |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r[0]} | {r[1]} | {r[2]} | {r[9]:.1f} | {r[3]:.4f} | {r[10]} | {r[4]:.1f} | {'yes' if r[5] else 'no'} | {r[6]['none']}/{r[6]['nn']}/{r[6]['nn_fuzzy']} | {r[7]:.1f} | {r[8]} |")
PY
