"""Engine-independent parts of a simulated rig, shared by the physics-engine plugins.

:mod:`tacframe.sim.gel` is the tactile model: a Tac3D-like marker gel's displacement field from
the contacts an engine reports on a pad and the object's motion relative to it. It is pure
numpy and knows no engine; an engine's tactile driver extracts the contacts in the pad's frame
and feeds a :class:`~tacframe.sim.gel.GelPad`.
"""
