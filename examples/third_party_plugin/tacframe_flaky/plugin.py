"""Entry point of tacframe-flaky (group ``tacframe``, name ``flaky``)."""
import tacframe
from tacframe import DriverSpec, Param

TACFRAME_PLUGIN_API = 1


def _make(params, ctx):
    from tacframe_flaky.driver import FlakySensor
    return FlakySensor(params, ctx)


@tacframe.hookimpl
def tacframe_drivers():
    return [DriverSpec("tactile", "flaky", _make, (
        Param("inner", dict, doc="the wrapped tactile driver: {driver: NAME, ...its parameters}"),
        Param("latency_s", float, 0.0, "extra delay before a frame is delivered", "s", min=0.0),
        Param("dropout_fraction", float, 0.0, "markers reported invalid in each frame",
              min=0.0, max=1.0),
        Param("stall_every_s", float, 0.0, "every so often the stream stalls (0: never)", "s",
              min=0.0),
        Param("stall_s", float, 0.2, "how long a stall lasts", "s", min=0.0),
    ), "wraps another tactile driver with latency, dropouts and stalls")]
