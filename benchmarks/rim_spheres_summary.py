"""Tables of "Shape of the rim: n spheres" (yade_scripts/BENCH_TESTS.md) from the jobs' JSON outputs.

Usage: python3 benchmarks/rim_spheres_summary.py [FOLDER]   (standard library only)
FOLDER (default results/bench_tests/rim_spheres) holds the outputs of benchmarks/rim_spheres_run.sh;
writes FOLDER/summary.json and prints the tables in Markdown.
"""
from __future__ import annotations

import json
import math
import re
import statistics as st
import sys
from pathlib import Path

FOLDER = Path(__file__).resolve().parents[1] / "results" / "bench_tests" / "rim_spheres"
TARGET = {"qq": 0.141, "qp": 0.124}          # the lab's rolling coefficients (paper)
INPUT = {"sliding": {"qq": 0.468, "qp": 0.545}, "drop": {"qq": 0.347, "qp": 0.455}}


def tip_slope(p: dict, n: int, back: int, down: int, mu_r: float) -> float:
    """Statics of an edge-on grain on members back, down tipping over down: (d + mu_r r) / h."""
    r = p["grain_thickness"] / 2
    a = p["grain_length"] / 2 - r
    b = (p["grain_width"] / 2 - r) / math.sin(2 * math.pi * (n // 4) / n)
    c = [(a * math.cos(2 * math.pi * k / n), b * math.sin(2 * math.pi * k / n)) for k in range(n)]
    (xb, yb), (xd, yd) = c[back], c[down]
    ln = math.hypot(xd - xb, yd - yb)
    ux, uy = (xd - xb) / ln, (yd - yb) / ln
    return (xd * ux + yd * uy + mu_r * r) / (r + abs(xb * uy - yb * ux))


def msd(v: list[float]) -> dict:
    return {"mean": st.mean(v) if v else None, "sd": st.stdev(v) if len(v) > 1 else None, "n": len(v)}


def fit(xs: list[float], ys: list[float]) -> dict:
    """Least squares y = f + s x with the standard errors of f and s."""
    n, mx, my = len(xs), st.mean(xs), st.mean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    s = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    f = my - s * mx
    res = [y - f - s * x for x, y in zip(xs, ys)]
    se = math.sqrt(sum(e * e for e in res) / (n - 2)) if n > 2 else float("nan")
    return {"floor": f, "slope": s, "se_floor": se * math.sqrt(1 / n + mx * mx / sxx), "se_slope": se / math.sqrt(sxx),
            "points": n}


def load(folder: Path) -> dict:
    runs = {}
    for f in sorted(folder.glob("*.json")):
        if f.name == "summary.json":
            continue
        r = json.loads(f.read_text())
        t = (folder / f"{f.stem}.time").read_text().split()
        r["_wall"], r["_cpu"] = float(t[0]), float(t[1]) + float(t[2])
        runs[f.stem] = r
    return runs


def main(argv: list[str]) -> None:
    folder = Path(argv[0]).resolve() if argv else FOLDER
    runs = load(folder)
    out: dict = {"theory_check": {}, "planar_random_spin": {}, "broadside_line": {}, "rolling_line": {},
                 "sliding": {}, "drop": {}, "drop_one_pose": {}, "planar_qq": {}, "times": {}}
    for name, r in runs.items():
        out["times"][name] = {"wall_s": r["_wall"], "cpu_s": round(r["_cpu"], 2)}
        n = r["params"]["grain_spheres"]
        if name.startswith("planar_rolling_qp_mu0_edge"):
            k, d = r["options"]["rest_edge"], r["detail"][0]
            th = tip_slope(r["params"], n, k, (k + 1) % n, 0.0)
            out["theory_check"].setdefault(n, {})[k] = {
                "edge": [k, (k + 1) % n], "rest_members": d["rest_members"], "settled": d["settled"],
                "tan_onset": d["tan_onset"], "theory": th, "rel_dev": d["tan_onset"] / th - 1, "motion": d["motion"]}
        elif name.startswith("rolling_qp_edge"):
            k, d = r["options"]["rest_edge"], r["detail"][0]
            out["broadside_line"].setdefault(n, {"edge": k, "inputs": {}})["inputs"][r["input"]["value"]] = {
                "tan_onset": d["tan_onset"], "theory": tip_slope(r["params"], n, k, (k + 1) % n, r["input"]["value"]),
                "motion": d["motion"], "rest_members": d["rest_members"]}
        elif name.startswith("planar_rolling_qp"):
            rows = []
            for d in r["detail"]:
                m, dn = d["rest_members"], d["rest_member_down"]
                th = tip_slope(r["params"], n, m[0] if m[1] == dn else m[1], dn, 0.0) if len(m) == 2 else None
                rows.append({"rest_members": m, "down": dn, "settled": d["settled"], "tan_onset": d["tan_onset"],
                             "theory": th, "rel_dev": d["tan_onset"] / th - 1 if th else None, "motion": d["motion"]})
            devs = [abs(x["rel_dev"]) for x in rows if x["rel_dev"] is not None]
            out["planar_random_spin"][n] = {
                "onset": msd([x["tan_onset"] for x in rows if x["tan_onset"] is not None]),
                "settled": sum(x["settled"] for x in rows), "two_member_rests": len(devs),
                "onsets_below_0.01": sum(x["tan_onset"] is not None and x["tan_onset"] < 0.01 for x in rows),
                "max_abs_rel_dev_two_member": max(devs) if devs else None, "repeats": rows}
        elif name.startswith("planar_rolling_qq"):
            out["planar_qq"][n] = {"all_onsets": msd(r["model_all_onsets"]["values"]), "motions": r["motion_counts"]}
        elif name.startswith("sliding"):
            out["sliding"].setdefault(n, {})[r["pair"]] = {
                "input": r["input"]["value"], "slides": msd(r["model"]["values"]),
                "all_onsets": msd(r["model_all_onsets"]["values"]), "motions": r["motion_counts"]}
        elif name.startswith(("drop_qp_flat", "drop_qp_pointdown")):
            d = r["detail"][0]
            out["drop_one_pose"].setdefault(n, {})[r["orientation"]] = {"e": d["e"], "e_velocity": d["e_velocity"]}
        elif name.startswith("drop"):
            out["drop"].setdefault(n, {})[r["pair"]] = {
                "input": r["input"]["value"], "e": msd(r["model"]["values"]),
                "direct_only": msd(r["model_direct_only"]["values"])}
    for pair in ("qp", "qq"):
        for n in sorted({r["params"]["grain_spheres"] for r in runs.values()}):
            reps = [(r["input"]["value"], d) for k, r in runs.items() if re.match(f"rolling_{pair}_mu", k)
                    and r["params"]["grain_spheres"] == n for d in r["detail"]]
            pts = [(x, d["tan_onset"]) for x, d in reps if d["motion"] == "roll"]  # the lab's way: every roll
            allp = [(x, d["tan_onset"]) for x, d in reps if d["tan_onset"] is not None]
            if len({x for x, _ in pts}) < 2:
                continue
            line = fit([x for x, _ in pts], [y for _, y in pts])
            need = (TARGET[pair] - line["floor"]) / line["slope"]
            line["mu_r_for_lab"] = need if need >= 0 else None
            line["lab"] = TARGET[pair]
            line["repeats"] = len(reps)
            line["rolls_resting_on_one_member"] = sum(d["motion"] == "roll" and d["rest_contacts"] < 2 for _, d in reps)
            line["not_rolls"] = sum(d["motion"] != "roll" for _, d in reps)
            line["per_input"] = {str(mu): msd([y for x, y in pts if x == mu]) for mu in sorted({x for x, _ in pts})}
            line["all_onsets_per_input"] = {str(mu): msd([y for x, y in allp if x == mu])
                                            for mu in sorted({x for x, _ in allp})}
            out["rolling_line"].setdefault(n, {})[pair] = line
    for n, b in out["broadside_line"].items():
        xs = sorted(b["inputs"])
        b.update(fit(xs, [b["inputs"][x]["tan_onset"] for x in xs]))
        b["theory_floor"] = tip_slope(runs[next(iter(runs))]["params"], n, b["edge"], (b["edge"] + 1) % n, 0.0)
        for pair in ("qp",):
            need = (TARGET[pair] - b["floor"]) / b["slope"]
            b["mu_r_for_lab"] = need if need >= 0 else None
    (folder / "summary.json").write_text(json.dumps(out, indent=1))
    f3 = lambda v: "—" if v is None else f"{v:.3f}"  # noqa: E731
    f4 = lambda v: "—" if v is None else f"{v:.4f}"  # noqa: E731
    pm = lambda m, f=f3: "—" if m["mean"] is None else f"{f(m['mean'])} ± {f(m['sd'])} ({m['n']})"  # noqa: E731
    print("| n | edge (members) | onset, planar, μr = 0 | statics | deviation | rest members |")
    for n, c in sorted(out["theory_check"].items()):
        for k, e in sorted(c.items()):
            print(f"| {n} | {e['edge']} | {f4(e['tan_onset'])} | {f4(e['theory'])} | {100 * e['rel_dev']:+.1f} % | "
                  f"{e['rest_members']} |")
    print("\n| n | planar, μr = 0, random spin: onset | settled | onsets < 0.01 | on two members: max deviation |")
    for n, c in sorted(out["planar_random_spin"].items()):
        dev = c["max_abs_rel_dev_two_member"]
        devs = "—" if dev is None else f"{100 * dev:.1f} % ({c['two_member_rests']})"
        print(f"| {n} | {pm(c['onset'], f4)} | {c['settled']} | {c['onsets_below_0.01']} | {devs} |")
    print("\n| n | broad-side edge | tan β at μr = 0.03 / 0.10 / 0.19 (statics) | floor | slope | μr for 0.124 |")
    for n, b in sorted(out["broadside_line"].items()):
        pts = " / ".join(f"{f4(v['tan_onset'])} ({f4(v['theory'])})" for _, v in sorted(b["inputs"].items()))
        need = f3(b["mu_r_for_lab"]) if b["mu_r_for_lab"] is not None else f"impossible (floor {f3(b['floor'])})"
        print(f"| {n} | {b['edge']} | {pts} | {f4(b['floor'])} (statics {f4(b['theory_floor'])}) | "
              f"{f3(b['slope'])} | {need} |")
    print("\n| n | pair | floor | slope | μr for the lab | tan β per input (all rolls) | "
          "rolls from a rest on one member / not a roll |")
    for n, d in sorted(out["rolling_line"].items()):
        for pair, ln in d.items():
            per = "; ".join(f"{mu}: {pm(m)}" for mu, m in ln["per_input"].items())
            need = f3(ln["mu_r_for_lab"]) if ln["mu_r_for_lab"] is not None else f"impossible (floor {f3(ln['floor'])})"
            print(f"| {n} | {pair} | {f3(ln['floor'])} ± {f3(ln['se_floor'])} | {f3(ln['slope'])} ± "
                  f"{f3(ln['se_slope'])} | {need} | {per} | {ln['rolls_resting_on_one_member']} / {ln['not_rolls']} of "
                  f"{ln['repeats']} |")
    print("\n| n | sliding qp (slides) | qp all | sliding qq (slides) | qq all | drop qp | qp direct | drop qq | qq direct |")
    for n in sorted(set(out["sliding"]) | set(out["drop"])):
        s, d = out["sliding"].get(n, {}), out["drop"].get(n, {})
        g = lambda dd, k, f: pm(dd[k][f]) if k in dd else "—"  # noqa: E731
        print(f"| {n} | {g(s, 'qp', 'slides')} | {g(s, 'qp', 'all_onsets')} | {g(s, 'qq', 'slides')} | "
              f"{g(s, 'qq', 'all_onsets')} | {g(d, 'qp', 'e')} | {g(d, 'qp', 'direct_only')} | {g(d, 'qq', 'e')} | "
              f"{g(d, 'qq', 'direct_only')} |")
    print("\n| n | drop on PLA, one member down | face down (all members at once) |")
    for n, c in sorted(out["drop_one_pose"].items()):
        print(f"| {n} | {f3(c.get('pointdown', {}).get('e'))} | {f3(c.get('flat', {}).get('e'))} |")
    print("\n| n | rolling on glued grains, all onsets per input |")
    for n, d in sorted(out["rolling_line"].items()):
        if "qq" in d:
            print(f"| {n} | " + "; ".join(f"{mu}: {pm(m)}" for mu, m in d["qq"]["all_onsets_per_input"].items()) + " |")
    print("\n| n | planar onset on glued grains, μr = 0 (all onsets) | motions |")
    for n, c in sorted(out["planar_qq"].items()):
        print(f"| {n} | {pm(c['all_onsets'])} | {c['motions']} |")
    print("\n| job | wall [s] | CPU [s] |")
    for k, t in out["times"].items():
        print(f"| {k} | {t['wall_s']:.0f} | {t['cpu_s']:.1f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
