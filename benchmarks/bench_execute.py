"""9. Execute: the simulated UR5 performs a demonstrated truss plan in seeded scenes.

The plan of ``truss_minimal_p2`` (tests/data/plan_truss_minimal_p2.json, the
output of ``vrdemo reason ... --taskgraph``) is executed in N scenes whose
parts start up to 3 cm and 15 degrees from the layout (seeds 1..N; 50 in a
full run, 6 with --quick). Success: every primitive's postcondition held and
the end state matches the demonstration's (recording's last poses and snaps:
same joins, 1 cm, 5 degrees). Each failure's reason is printed. Real-time
factor = simulated seconds / wall seconds, against a baseline in the same
run: the bare world stepped for the same simulated time. Targets: >= 95%
success, >= 5x real time.

The same plan is also performed as a py_trees behaviour tree
(``vrdemo execute --behaviour-tree``, ``sim.robot.trees``) in the same
scenes, judged the same way. Targets: the same success rate as the executor's,
and in every scene the same end state (the same verdict, the same joins,
every part within the judge's 1 cm and 5 degrees of where the executor put it).
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import common as C

NAME = "execute"
ROOT = Path(__file__).resolve().parent.parent


def run(quick: bool = False, seed: int = 0) -> dict:
    from vrdemo.reasoner.rules import load_rules
    from vrdemo.sim.robot.check import compare
    from vrdemo.sim.robot.executor import execute
    from vrdemo.sim.robot.trees import execute_tree
    from vrdemo.sim.robot.world import RobotWorld
    from vrdemo.sim.scene import load_scene
    doc = json.loads((ROOT / "tests" / "data" / "plan_truss_minimal_p2.json").read_text())
    rec = ROOT / "sim" / "examples" / "truss_minimal_p2.jsonl.gz"
    scene, rules = load_scene("truss_small"), load_rules()
    n = 6 if quick else 50
    ok, rows, sim_t, wall_t, base_wall, worst = 0, [], 0.0, 0.0, 0.0, [0.0, 0.0]
    ok_tree, same, tree_rows, tree_wall = 0, 0, [], 0.0
    for s in range(seed + 1, seed + n + 1):
        w = RobotWorld(scene, seed=s)
        rep = execute(doc, w, rules, out=lambda line: None, recording=rec)
        mine = w.end_state()
        w.close()
        t = RobotWorld(scene, seed=s)
        rep_tree = execute_tree(doc, t, rules, out=lambda line: None, recording=rec)
        theirs = t.end_state()
        t.close()
        tree_wall += rep_tree.wall_time
        ok_tree += rep_tree.ok
        agree = compare(mine, theirs, sorted(mine.poses))
        if rep_tree.ok == rep.ok and agree.ok:
            same += 1
        else:
            why = rep_tree.failure or "; ".join(rep_tree.verdict.reasons) or "its verdict differs"
            tree_rows.append([s, "ok" if rep.ok else "failed", "ok" if rep_tree.ok else "failed",
                              (why if not rep_tree.ok else "; ".join(agree.reasons))[:120]])
        sim_t += rep.sim_time
        wall_t += rep.wall_time
        ok += rep.ok
        if rep.verdict is not None and rep.verdict.errors:
            worst[0] = max(worst[0], max(d for d, _ in rep.verdict.errors.values()))
            worst[1] = max(worst[1], max(a for _, a in rep.verdict.errors.values()))
        if not rep.ok:
            why = rep.failure or "; ".join(rep.verdict.reasons)
            print(f"  seed {s}: {why}", flush=True)
            rows.append([s, why[:140]])
        b = RobotWorld(scene, seed=s)
        t0 = time.perf_counter()
        b.step(rep.sim_time)
        base_wall += time.perf_counter() - t0
        b.close()
    rate = ok / n
    C.table(f"execute: truss_minimal_p2 in {n} seeded scenes", ["seed", "failure"], rows or [["-", "none"]])
    C.target(NAME, f"success over {n} scenes", f"{ok}/{n} ({rate:.0%})", ">= 95%", rate >= 0.95)
    rtf = sim_t / wall_t
    C.target(NAME, "worst part error against the person's end", f"{worst[0] * 100:.2f} cm, {worst[1]:.2f} deg",
             "< 1 cm, < 5 deg", None, "a finished assembly rests tipped onto its rods", info=True)
    C.target(NAME, "simulated time per scene", f"{sim_t / n:.1f} s", "", None, info=True)
    C.target(NAME, "real-time factor", f"{rtf:.1f}x (bare world {sim_t / base_wall:.1f}x)", ">= 5x", rtf >= 5.0)
    C.table(f"execute --behaviour-tree: the same plan as a py_trees tree in the same {n} scenes",
            ["seed", "execute", "py_trees", "difference"], tree_rows or [["-", "-", "-", "none"]])
    C.target(NAME, f"py_trees run: success over {n} scenes", f"{ok_tree}/{n} ({ok_tree / n:.0%})",
             f"execute's ({ok}/{n})", ok_tree == ok)
    C.target(NAME, "py_trees run: the same end state as execute", f"{same}/{n} scenes", f"{n}/{n}", same == n,
             "same verdict and joins, every part within 1 cm and 5 deg")
    C.target(NAME, "py_trees run: wall time per scene", f"{tree_wall / n:.1f} s (execute {wall_t / n:.1f} s)", "",
             None, info=True)
    return {"rate": rate, "rtf": rtf, "rate_tree": ok_tree / n, "same": same}


if __name__ == "__main__":
    import sys
    run("--quick" in sys.argv)
