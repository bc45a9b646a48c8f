"""Going on after the success (``task.stop_within_deg``), in every engine: the paper's score is
untouched, and the object is held with a margin inside the window."""
import tacframe

from ..rigs import host_of
from .conftest import example


class Errors:
    """Each cycle's orientation error."""

    def __init__(self):
        self.deg = []

    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        self.deg.append(record.error_deg)


def test_going_on_keeps_the_papers_episode_and_holds_inside_the_window(engine, tacframe_manager):
    """The glue bottle in contact enters the window within a hundredth of a degree of its edge.
    The paper stops there; going on, every cycle up to that sample is the same, bit for bit, the
    success is scored on it, and the object is then held within 2.5° of the target about the
    pivot axis."""
    runs = {}
    for aim in ("null", "2.5"):
        errors = Errors()
        host = host_of(tacframe_manager, example(engine, "contact"), "world.object=glue_bottle",
                       f"task.stop_within_deg={aim}", observers=[errors])
        runs[aim] = host.run(), errors.deg
    (paper, paper_deg), (going, going_deg) = runs["null"], runs["2.5"]
    assert paper["outcome"] == going["outcome"] == "success", (paper, going)
    assert going_deg[:len(paper_deg)] == paper_deg
    assert going["reason"] == paper["reason"] and paper_deg[-1] > 4.5
    phase = going["phases"][0]
    assert "went_on" not in paper["phases"][0]
    assert phase["went_on"]["s"] > 0 and "within 2.5° of the target" in phase["went_on"]["reason"]
    assert phase["final_error_deg"] < paper_deg[-1] - 1.5
    assert going["held"] and phase["hold_max_error_deg"] < 4.0
