"""The bench's scoring and tables: each episode's cell label, Tables I and II beside the paper's
with their agreement, Wilson intervals, held success beside the paper's score, the sweep's and
the object bench's summaries (``tacframe bench``), and the provenance line they open with."""
from __future__ import annotations

import os
import sys
import time
from collections import Counter

OBJECTS = ("board_eraser", "glue_bottle", "glue_stick", "mouse", "stapler")
GROUPS = ("NTO", "NCB", "NC", "NOA", "CG")
SCENARIOS = ("contact", "air")

# The paper's results (METHOD.md, Tables I and II): object -> group -> cell.
PAPER = {
    "contact": {
        "board_eraser": ("ST", "ok", "SL", "ST&SL", "ok"),
        "glue_bottle": ("ST", "ok", "SL", "ST&SL", "ok"),
        "glue_stick": ("ST", "SL", "SL", "ST&SL", "ok"),
        "mouse": ("SL", "SL", "SL", "ST&SL", "ok"),
        "stapler": ("ST", "ok", "ok", "SL", "ok"),
    },
    "air": {
        "board_eraser": ("ST", "ok", "SL", "SL", "ok"),
        "glue_bottle": ("ok", "ok", "SL", "ST", "ok"),
        "glue_stick": ("ok", "ok", "SL", "SL", "ok"),
        "mouse": ("ST", "ok", "SL", "ST", "ok"),
        "stapler": ("ok", "ok", "ST&SL", "ST", "ok"),
    },
}


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (95 % for z = 1.96)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def cell_label(record: dict) -> str:
    """ok, ST, SL or ST&SL for one episode; an abort is its own label."""
    if record["outcome"] == "success":
        return "ok"
    modes = record.get("failure_modes") or []
    if record["outcome"] in ("aborted", "interrupted"):
        return "ABORT"
    return "&".join(m for m in ("ST", "SL") if m in modes) or "ST"


def summarise(records: list[dict], seeds: int) -> dict:
    """scenario -> object -> group -> label text."""
    table: dict = {s: {o: {} for o in OBJECTS} for s in SCENARIOS}
    for s in SCENARIOS:
        for o in OBJECTS:
            for g in GROUPS:
                labels = [cell_label(r) for r in records
                          if (r["scenario"], r["object"], r["group"]) == (s, o, g)]
                if not labels:
                    table[s][o][g] = "-"
                    continue
                label, count = Counter(labels).most_common(1)[0]
                table[s][o][g] = label if seeds == 1 else f"{label} {count}/{len(labels)}"
    return table


def format_tables(table: dict) -> str:
    out = []
    for s, title in (("contact", "Table I, with object-environment contact"),
                     ("air", "Table II, without environment contact")):
        out.append(f"### {title}\n")
        out.append("| object | " + " | ".join(GROUPS) + " | | paper: " + " | ".join(GROUPS) + " |")
        out.append("|---" * (2 * len(GROUPS) + 2) + "|")
        agree = total = 0
        for o in OBJECTS:
            ours = [table[s][o][g] for g in GROUPS]
            paper = PAPER[s][o]
            for a, b in zip(ours, paper):
                if a != "-":
                    total += 1
                    agree += a.split(" ")[0] == b
            out.append(f"| {o.replace('_', ' ')} | " + " | ".join(ours) + " | | " +
                       " | ".join(paper) + " |")
        out.append(f"\nAgreement with the paper, cell by cell: {agree}/{total}\n")
    return "\n".join(out)


# A success reached while the object still turns this fast passed through the target rather
# than stopped at it: 100°/s is 3.3° per 30 Hz cycle, a third of the 10° success window, where
# a breakaway swing turns 12-17° per cycle (docs/findings.md, "The robustness sweep").
SWINGING_DEG_S = 100.0


def swinging_through(record: dict) -> bool:
    """Whether an episode ended with the object turning faster than SWINGING_DEG_S in the hand
    (the last phase's ``final_rate_deg_s``, from the last two pose measurements)."""
    phases = record.get("phases") or [{}]
    return phases[-1].get("final_rate_deg_s", 0.0) > SWINGING_DEG_S


def rate(k: int, n: int) -> str:
    """``k/n = p % [lo %, hi %]``, with the 95 % Wilson interval."""
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {100 * k / max(n, 1):.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def held_summary(records: list[dict]) -> str:
    """Success (the paper's score) and held success per scenario and group."""
    lines = ["| scenario | group | success [95 % Wilson] | held [95 % Wilson] |", "|---|---|---|---|"]
    for s in SCENARIOS:
        for g in GROUPS:
            rs = [r for r in records if r["scenario"] == s and r["group"] == g]
            if rs:
                ok = sum(r["outcome"] == "success" for r in rs)
                held = sum(bool(r.get("held")) for r in rs)
                lines.append(f"| {s} | {g} | {rate(ok, len(rs))} | {rate(held, len(rs))} |")
    return "\n".join(lines) + "\n"


def sweep_summary(records: list[dict]) -> str:
    lines = ["| scenario | group | success | 95 % Wilson | held | 95 % Wilson | failures (ST / SL / "
             "ST&SL / other) |", "|---|---|---|---|---|---|---|"]
    for s in SCENARIOS:
        for g in GROUPS:
            rs = [r for r in records if r["scenario"] == s and r["group"] == g]
            if not rs:
                continue
            labels = Counter(cell_label(r) for r in rs)
            k, n = labels["ok"], len(rs)
            lo, hi = wilson(k, n)
            h = sum(bool(r.get("held")) for r in rs)
            hlo, hhi = wilson(h, n)
            other = n - k - labels["ST"] - labels["SL"] - labels["ST&SL"]
            lines.append(f"| {s} | {g} | {k}/{n} = {100 * k / n:.1f} % | [{100 * lo:.1f} %, "
                         f"{100 * hi:.1f} %] | {h}/{n} = {100 * h / n:.1f} % | [{100 * hlo:.1f} %, "
                         f"{100 * hhi:.1f} %] | {labels['ST']} / {labels['SL']} / "
                         f"{labels['ST&SL']} / {other} |")
    by_obj = ["", f"| scenario | object | success | held | of which still turning > "
                  f"{SWINGING_DEG_S:g}°/s at the stop |", "|---|---|---|---|---|"]
    for s in SCENARIOS:
        for o in OBJECTS:
            rs = [r for r in records if r["scenario"] == s and r["object"] == o]
            if rs:
                ok = [r for r in rs if r["outcome"] == "success"]
                swinging = sum(swinging_through(r) for r in ok)
                held = sum(bool(r.get("held")) for r in rs)
                by_obj.append(f"| {s} | {o.replace('_', ' ')} | {len(ok)}/{len(rs)} | "
                              f"{held}/{len(rs)} | {swinging} |")
    return "\n".join(lines + by_obj) + "\n"


def aborted_kind(record: dict) -> str | None:
    """An aborted episode of the object bench: "grasp failed" (the pads did not hold the object
    after settling), "not loaded" (a config error: the object's file builds no rigid object),
    or "aborted" (a fault); None for any other outcome."""
    if record["outcome"] != "aborted":
        return None
    if "grasp failed" in record.get("reason", ""):
        return "grasp failed"
    return "not loaded" if record.get("exit_code") == 2 else "aborted"


def attempted(record: dict) -> bool:
    """Whether the object bench attempted the episode: its object loaded and was not refused."""
    return record["outcome"] != "refused" and aborted_kind(record) != "not loaded"


def off_axis_miss(record: dict) -> bool:
    """Whether the episode's last phase ended outside the success window about the axes other
    than the pivot axis (the phase record's ``off_axis_miss``)."""
    phases = record.get("phases") or [{}]
    return bool(phases[-1].get("off_axis_miss"))


def _cells(records: list[dict]):
    """The object bench's rows: (library, scenario, its records) for each pair that has any."""
    for lib in dict.fromkeys(r.get("library", "") for r in records):
        for s in SCENARIOS:
            rs = [r for r in records if r.get("library", "") == lib and r["scenario"] == s]
            if rs:
                yield lib or "-", s, rs


def objects_summary(records: list[dict]) -> str:
    """The object bench: per library and scenario, success, held success and the refused share,
    each with its Wilson interval, and every other outcome counted, so that a row's counts sum
    to its episodes; the same of the episodes attempted; where the stalls end; then every
    object's counts."""
    lines = ["| library | scenario | episodes | success [95 % Wilson] | held [95 % Wilson] | "
             "refused | grasp failed | not loaded | aborted | failures (ST / SL / ST&SL) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for lib, s, rs in _cells(records):
        n = len(rs)
        labels = Counter(cell_label(r) for r in rs if r["outcome"] in ("slipped", "stopped"))
        ok = sum(r["outcome"] == "success" for r in rs)
        held = sum(bool(r.get("held")) for r in rs)
        refused = sum(r["outcome"] == "refused" for r in rs)
        aborted = Counter(aborted_kind(r) for r in rs)
        lines.append(f"| {lib} | {s} | {n} | {rate(ok, n)} | {rate(held, n)} | "
                     f"{rate(refused, n)} | {aborted['grasp failed']} | "
                     f"{aborted['not loaded']} | {aborted['aborted']} | {labels['ST']} / "
                     f"{labels['SL']} / {labels['ST&SL']} |")
    lines += ["", "Of the episodes attempted (loaded and not refused):", "",
              "| library | scenario | attempted | success [95 % Wilson] | held [95 % Wilson] |",
              "|---|---|---|---|---|"]
    for lib, s, rs in _cells(records):
        rs = [r for r in rs if attempted(r)]
        if rs:
            ok = sum(r["outcome"] == "success" for r in rs)
            held = sum(bool(r.get("held")) for r in rs)
            lines.append(f"| {lib} | {s} | {len(rs)} | {rate(ok, len(rs))} | "
                         f"{rate(held, len(rs))} |")
    lines += ["", "Where the stalls end: a stall that ends the success tolerance or more off the "
              "pivot axis, about the other axes, is outside the window whatever turns the object "
              "about the pivot axis. The last column is the success share were every other "
              "episode loaded and not refused a success: the most a change acting about the "
              "pivot axis alone could reach.", "",
              "| library | scenario | stalls | ending off the pivot axis | success at most "
              "[95 % Wilson] |", "|---|---|---|---|---|"]
    for lib, s, rs in _cells(records):
        stalls = [r for r in rs if r["outcome"] == "stopped"]
        off = sum(off_axis_miss(r) for r in stalls)
        lines.append(f"| {lib} | {s} | {len(stalls)} | {off} | "
                     f"{rate(sum(map(attempted, rs)) - off, len(rs))} |")
    lines += ["", "| object | scenario | success | held | outcomes | a failure's reason |",
              "|---|---|---|---|---|---|"]
    groups: dict = {}
    for r in records:
        groups.setdefault((r["object"], r["scenario"]), []).append(r)
    for (obj, s), rs in groups.items():
        ok = sum(r["outcome"] == "success" for r in rs)
        held = sum(bool(r.get("held")) for r in rs)
        outcomes = ", ".join(f"{k} {v}" for k, v in Counter(r["outcome"] for r in rs).items())
        why = next((str(r.get("reason", "")) for r in rs if r["outcome"] != "success"), "")
        lines.append(f"| {obj} | {s} | {ok}/{len(rs)} | {held}/{len(rs)} | {outcomes} | "
                     f"{why.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def cpu() -> str:
    """The CPU as /proc/cpuinfo names it, with its family and model where it gives them (a VM's
    "AMD EPYC" says no more), else as platform does; and the core count."""
    import platform
    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if not line.strip():
                    break                       # the first processor's block
                key, _, value = line.partition(":")
                fields[key.strip()] = value.strip()
    except OSError:
        pass
    name = fields.get("model name") or platform.processor() or platform.machine()
    if "cpu family" in fields:
        name += f" (family {fields['cpu family']}, model {fields.get('model', '?')})"
    return f"{name}, {os.cpu_count()} cores"


def provenance() -> str:
    """What a bench's figures carry: the version, the date, the command, and the machine and
    libraries. The machine belongs there: numpy's OpenBLAS picks its matrix kernels by CPU, which
    round the same products differently, and a chaotic episode can then end differently
    (docs/simulation.md, "Reproducibility")."""
    import platform
    from importlib import metadata

    from tacframe import __version__
    libs = []
    for name in ("numpy", "pybullet", "mujoco"):
        try:
            libs.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            pass
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    command = " ".join(["tacframe", *sys.argv[1:]])
    return (f"tacframe {__version__}, {when}, `{command}`; {cpu()}, "
            f"Python {platform.python_version()}, {', '.join(libs)}\n\n")
