"""Engine-independent parts of a simulated rig, shared by the physics-engine plugins.

:mod:`tacframe.sim.gel` is the tactile model: a Tac3D-like marker gel's displacement field from
the contacts an engine reports on a pad and the object's motion relative to it. It is pure
numpy and knows no engine; an engine's tactile driver extracts the contacts in the pad's frame
and feeds a :class:`~tacframe.sim.gel.GelPad`.
"""
from __future__ import annotations

from pathlib import Path


def engine_spec(name: str, plugin_file: str, description: str):
    """An engine plugin's :class:`tacframe.registry.EngineSpec`: the configs the benches run on
    it, one per scenario the benches run (tacframe.bench_tables.SCENARIOS), as the plugin ships
    them in its folder's ``configs/SCENARIO.yaml`` (examples/ links to them)."""
    from tacframe.bench_tables import SCENARIOS
    from tacframe.registry import EngineSpec
    folder = Path(plugin_file).with_name("configs")
    return EngineSpec(name, {s: str(folder / f"{s}.yaml") for s in SCENARIOS}, description)
