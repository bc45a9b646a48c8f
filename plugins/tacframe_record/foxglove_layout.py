"""The Foxglove layout shipped for tacframe's recordings and live view
(examples/foxglove-layout.json), built with the SDK's layout types: the 3D panel on the hand,
the pads' marker fields and the object; plots of the orientation error, the grip force, |S1|
and S2, and each action's part; the event log.

Regenerate the file with ``python -m tacframe_record.foxglove_layout examples/foxglove-layout.json``
(a test checks that it matches)."""
from __future__ import annotations

import sys


def build():
    from foxglove import layouts as L

    def plot(title: str, *paths: str):
        return L.PlotPanel(title=title, config=L.PlotConfig(
            paths=[L.PlotSeries(value=p, enabled=True, timestamp_method="receiveTime")
                   for p in paths], show_legend=True))
    three_d = L.ThreeDeePanel(title="hand, pads and object", config=L.ThreeDeeConfig(
        follow_tf="hand", fixed_frame="world"))
    plots = L.SplitContainer(direction="column", items=[
        L.SplitItem(content=plot("orientation error (deg)", "/pose.error_deg")),
        L.SplitItem(content=plot("grip force (N)", "/command.force_n",
                                 "/state/gripper.force_n")),
        L.SplitItem(content=plot("tactile features (mm)", "/features.slip_mm",
                                 "/features.s2_mm")),
        L.SplitItem(content=plot("actions", "/actions.task_dn", "/actions.constraint_dn")),
    ])
    return L.Layout(content=L.SplitContainer(direction="row", items=[
        L.SplitItem(proportion=3, content=L.SplitContainer(direction="column", items=[
            L.SplitItem(proportion=3, content=three_d),
            L.SplitItem(proportion=1, content=L.LogPanel(title="events")),
        ])),
        L.SplitItem(proportion=2, content=plots),
    ]))


if __name__ == "__main__":
    text = build().to_json()
    if len(sys.argv) > 1:
        with open(sys.argv[1], "w") as f:
            f.write(text + "\n")
    else:
        print(text)
