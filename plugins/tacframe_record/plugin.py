"""Entry point of the recording plugin (group ``tacframe``, name ``record``)."""
from __future__ import annotations

import json
import sys

import tacframe
from tacframe.registry import CommandSpec

TACFRAME_PLUGIN_API = 1


@tacframe.hookimpl
def tacframe_observers(options):
    """``record``: an MCAP path. ``plot``: a PNG to draw when the episode ends (from the
    recording, or from a temporary one that is removed afterwards). ``live``: a port for
    Foxglove's WebSocket server (live.py)."""
    path, png, live = options.get("record"), options.get("plot"), options.get("live")
    out = []
    if path or png:
        from tacframe_record.recorder import McapRecorder, PlottingRecorder
        out.append(PlottingRecorder(path, png) if png else McapRecorder(path))
    if live is not None:
        from tacframe_record.live import LiveView
        out.append(LiveView(live, options.get("live_speed", 1.0)))
    return out


def _plot_args(p):
    p.add_argument("recording", help="a tacframe .mcap recording")
    p.add_argument("-o", "--out", required=True, help="the PNG to write")


def _plot(args) -> int:
    from tacframe_record.plot import plot
    info = plot(args.recording, args.out)
    waited = info["cycles"] - info["commanded"]
    print(f"{args.out}: {info['cycles']} cycles"
          + (f", the method waiting in {waited} of them" if waited else "")
          + ("" if info["complete"] else " (recording cut short)"), file=sys.stderr)
    return 0


def _replay_args(p):
    p.add_argument("recording", help="a tacframe .mcap recording")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="change the recorded config before replaying (dotted key)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")


def _replay(args) -> int:
    from tacframe_record.replay import replay
    r = replay(args.recording, args.overrides)
    if args.json:
        print(json.dumps(r))
    elif r["mismatches"] == 0:
        print(f"replay: {r['compared']} commands, all identical to the recording")
    else:
        print(f"replay: {r['mismatches']} of {r['compared']} commands differ; first at cycle "
              f"{r['first_divergence']['cycle']}: {r['first_divergence']}")
    return 0 if r["mismatches"] == 0 else 1


@tacframe.hookimpl
def tacframe_commands():
    return [CommandSpec("plot", "plot a recording like the paper's Fig. 4", _plot_args, _plot),
            CommandSpec("replay", "re-run the controller on a recording and compare", _replay_args,
                        _replay)]
