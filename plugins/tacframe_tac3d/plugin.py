"""Entry point of the Tac3D plugin (group ``tacframe``, name ``tac3d``)."""
from __future__ import annotations

import sys
import time

import tacframe
from tacframe import DriverSpec, Param
from tacframe.registry import CommandSpec

TACFRAME_PLUGIN_API = 1


def _sensor(params, ctx):
    from tacframe_tac3d.driver import Tac3DSensor
    return Tac3DSensor(params, ctx)


PARAMS = (
    Param("address", str, "127.0.0.1", "address to bind; 0.0.0.0 only if you mean every interface"),
    Param("port", int, 9988, "UDP port (the SDK's default)", min=0, max=65535),
    Param("sn", (str, type(None)), None, "take only this sensor's frames (e.g. AD2-0065L)"),
    Param("max_pending_frames", int, 64, "incomplete frames kept at most", min=1),
    Param("max_frame_age_s", float, 1.0, "an incomplete frame older than this is dropped", "s",
          min=0.0),
)


@tacframe.hookimpl
def tacframe_drivers():
    return [DriverSpec("tactile", "tac3d", _sensor, PARAMS, "Tac3D over its UDP stream")]


def _configure(p):
    sub = p.add_subparsers(dest="tac3d", metavar="ACTION", required=True)
    s = sub.add_parser("send", help="stream Tac3D frames to an address: a synthetic pattern, a "
                       "recording or a simulated episode")
    s.add_argument("--to", default="127.0.0.1:9988", help="HOST:PORT (default 127.0.0.1:9988)")
    s.add_argument("--sn", default="AD2-0065L", help="the serial number to send as")
    s.add_argument("--pattern", default="shear", choices=("shear", "twist", "press", "still"),
                   help="a contact 8 mm in radius sheared or twisted back and forth at 0.5 Hz, "
                        "a press sliding back and forth, or no contact (default shear)")
    s.add_argument("--rate", type=float, default=30.0, help="frames per second")
    s.add_argument("--seconds", type=float, default=10.0, help="how long to stream (default 10)")
    s.add_argument("--from-recording", metavar="MCAP", help="stream a tacframe recording's frames "
                   "instead of a pattern (needs the record plugin)")
    s.add_argument("--sensor", default=None, help="with --from-recording: which sensor's frames, "
                   "e.g. tactile.left (default: the first)")
    s.add_argument("--from-sim", metavar="CONFIG", help="run a simulated episode (the method in "
                   "lock-step, paced to real time) and stream each tactile sensor's frames")
    s.add_argument("--sim-sns", default="AD2-0065L,AD2-0066R",
                   help="with --from-sim: the serial numbers of the config's sensors, in order")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="with --from-sim: override a key of the config")


def _run(args) -> int:
    from tacframe.errors import UsageError
    from tacframe_tac3d.sender import Sender
    host, _, port = args.to.rpartition(":")
    if not host or not port.isdigit():
        raise UsageError(f"--to {args.to!r}: expected HOST:PORT")
    if args.from_sim:
        return _from_sim(args, (host, int(port)))
    s = Sender((host, int(port)), args.sn)
    try:
        if args.from_recording:
            frames, source = _recorded_frames(args.from_recording, args.sensor)
            n = s.replay(frames, args.rate)
            what = f"{source} from {args.from_recording}"
        else:
            n = s.run(args.pattern, args.rate, args.seconds)
            what = args.pattern
    finally:
        s.close()
    print(f"tac3d send: {n} frames of {what} as {args.sn} to {args.to}; commands heard: "
          f"{[c.decode(errors='replace') for c in s.commands]}", file=sys.stderr)
    return 0


class _SimStreamer:
    """An observer of a simulated episode: each cycle's new tactile frames go out as Tac3D
    datagrams, one serial number per sensor, and the episode is held back to real time."""

    def __init__(self, target: tuple, sns: list[str]):
        from tacframe_tac3d.sender import Sender
        self.target, self.sns = target, sns
        self.senders: dict = {}
        self.last: dict = {}
        self.sent = 0
        self.wall0 = time.monotonic()
        self._make = Sender

    @tacframe.hookimpl
    def tacframe_cycle(self, record) -> None:
        for f in record.frames:
            if f is None or self.last.get(f.sensor_id) == f.frame_index:
                continue
            s = self.senders.get(f.sensor_id)
            if s is None:
                if len(self.senders) == len(self.sns):
                    continue                     # more sensors than serial numbers
                s = self.senders[f.sensor_id] = self._make(self.target, self.sns[len(self.senders)])
            s.ref = f.positions_mm - f.displacements_mm
            s.poll_commands(f.displacements_mm)
            s.send_frame(f.displacements_mm, f.timestamp_s)
            self.last[f.sensor_id] = f.frame_index
            self.sent += 1
        time.sleep(max(0.0, self.wall0 + record.t_s - time.monotonic()))

    def close(self) -> None:
        for s in self.senders.values():
            s.close()


def _from_sim(args, target: tuple) -> int:
    from tacframe import config
    from tacframe.host import Host
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    from tacframe.plugins import default_manager
    m = default_manager()
    cfg = config.load(args.from_sim, m.registry, args.overrides, require=("tactile", "gripper",
                      "arm", "pose", "task"), task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    streamer = _SimStreamer(target, [sn for sn in args.sim_sns.split(",") if sn])
    try:
        result = Host(cfg, m, observers=[streamer], quiet=True).run()
    finally:
        streamer.close()
    sns = {role: s.sn for role, s in streamer.senders.items()}
    print(f"tac3d send: {streamer.sent} frames of {args.from_sim} ({result['outcome']}) to "
          f"{args.to}, as {sns}", file=sys.stderr)
    return 0


def _recorded_frames(path: str, sensor: str | None):
    from tacframe.errors import UsageError
    try:
        from tacframe_record import codec
        from tacframe_record.reader import read
    except ImportError:
        raise UsageError("--from-recording needs the record plugin") from None
    topics, _ = read(path)
    names = sorted(t for t in topics if t.startswith("/tactile/"))
    if not names:
        raise UsageError(f"{path} holds no tactile frames")
    topic = f"/tactile/{sensor}" if sensor else names[0]
    if topic not in topics:
        raise UsageError(f"{path} has no {topic}; it has {', '.join(names)}")
    frames = [(codec.unpack(m["positions_mm"]), codec.unpack(m["displacements_mm"]))
              for m in topics[topic]]
    return frames, topic


@tacframe.hookimpl
def tacframe_commands():
    return [CommandSpec("tac3d", "Tac3D tools: `tacframe tac3d send`", _configure, _run)]
