"""Entry point of the PyBullet plugin (group ``tacframe``, name ``pybullet``)."""
import tacframe

TACFRAME_PLUGIN_API = 1


@tacframe.hookimpl
def tacframe_drivers():
    return []
