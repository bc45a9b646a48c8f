"""``tacframe plot PATH.mcap -o FIG.png``: a figure like the paper's Fig. 4 (matplotlib, Agg).

Top: the orientation error with the success tolerance, the grip force on a second axis, arrows
for the task-oriented (red) and coordinating (green) actions, a marker per probe and per update,
and the outcome. Bottom: |S1| with d_lim, and S2.
"""
from __future__ import annotations

import numpy as np

from tacframe_record.reader import read


def _task_value(task: dict, key: str) -> float:
    """A task key as the run used it: the first phase's, else the task's, else the default
    (tacframe.method.params, the one place defaults live)."""
    from tacframe.method.params import TASK_PARAMS
    from tacframe.params import default_of
    phase = (task.get("phases") or [{}])[0]
    return float(phase.get(key, task.get(key, default_of(TASK_PARAMS, key))))


def plot(path: str, out: str) -> dict:
    from tacframe.extras import require
    require("matplotlib", "plot").use("Agg")
    import matplotlib.pyplot as plt
    topics, complete = read(path)
    meta = (topics.get("/meta") or [{}])[0]
    task = ((meta.get("config") or {}).get("task") or {})
    tol, d_lim = _task_value(task, "success_tolerance_deg"), _task_value(task, "slip_threshold_mm")
    pose = topics.get("/pose", [])
    cmd = [c for c in topics.get("/command", []) if "force_n" in c]
    feats = topics.get("/features", [])
    acts = topics.get("/actions", [])
    events = topics.get("/events", [])
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 2]})
    t = np.array([p["t_s"] for p in pose])
    err = np.array([p["error_deg"] for p in pose])
    ax.plot(t, err, "k-", lw=1.6, label="orientation error")
    ax.axhline(tol, color="k", ls=":", lw=1, label=f"success < {tol:g}°")
    ax.set_ylabel("error to target (deg)")
    fx = ax.twinx()
    fx.plot([c["t_s"] for c in cmd], [c["applied"]["force_n"] for c in cmd], "b-", lw=1.2,
            label="grip force")
    fx.set_ylabel("grip force (N)", color="b")
    top = float(np.nanmax(err)) if len(err) else 1.0
    for a in acts[::3]:
        task_m = np.asarray(a.get("task_m", [0, 0, 0]))
        coor_m = np.asarray(a.get("coordinating_m", [0, 0, 0]))
        rot = np.asarray(a.get("rotation_rpy_rad", [0, 0, 0]))
        if np.linalg.norm(task_m) > 0:
            ax.annotate("", (a["t_s"], top * 1.02), (a["t_s"], top * 0.92),
                        arrowprops={"arrowstyle": "->", "color": "r", "lw": 0.8})
        if np.linalg.norm(coor_m) > 0 or np.linalg.norm(rot) > 0:
            ax.annotate("", (a["t_s"], top * 0.88), (a["t_s"], top * 0.78),
                        arrowprops={"arrowstyle": "->", "color": "g", "lw": 0.8})
    probes = [e["t_s"] for e in events if e["kind"] == "probe"]
    updates = [e["t_s"] for e in events if e["kind"] == "update"]
    ax.plot(probes, [top * 0.7] * len(probes), "|", color="0.5", ms=6, label="probe")
    ax.plot(updates, [top * 0.7] * len(updates), "v", color="m", ms=6, label="update")
    stops = [(e["t_s"], e["detail"]["error_deg"]) for e in events if e["kind"] == "early_stop"]
    if stops:
        ax.plot(*zip(*stops), "o", mfc="none", color="tab:orange", ms=7, label="early stop")
    outcome = (topics.get("/outcome") or [{}])[0]
    title = f"{outcome.get('outcome', 'cut short' if not complete else '?')}: {outcome.get('reason', '')}"
    ax.set_title(title, fontsize=10)
    lines = ax.get_legend_handles_labels()
    lines2 = fx.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0] + [plt.Line2D([], [], color="r"), plt.Line2D([], [], color="g")],
              lines[1] + lines2[1] + ["task-oriented action", "coordinating action"],
              fontsize=7, loc="upper right")
    tf = [f["t_s"] for f in feats]
    bx.plot(tf, [f["slip_mm"] for f in feats], "c-", lw=1.2, label="|S1| (mm)")
    limits = [(a["t_s"], a["d_lim_mm"]) for a in acts if "d_lim_mm" in a]
    if limits:              # as the controller used it each cycle (a share of the indentation)
        bx.plot(*zip(*limits), "c:", lw=1, label="d_lim (mm)")
    else:
        bx.axhline(d_lim, color="c", ls=":", lw=1, label=f"d_lim {d_lim:g} mm")
    bx.plot(tf, [f["s2_mm"] for f in feats], "m-", lw=1.2, label="S2 (mm)")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("tactile features")
    bx.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    series = {"error": len(err), "force": len(cmd), "S1": len(feats), "S2": len(feats),
              "probes": len(probes), "updates": len(updates), "early_stops": len(stops),
              "d_lim": len(limits)}
    # Every cycle carries the pose; a command only where the method acted, not where it waited
    # (an early stop, a safe hold).
    return {"cycles": len(pose), "commanded": len(cmd), "complete": complete, "out": out,
            "series": series,
            "d_lim_mm": d_lim, "tolerance_deg": tol}
