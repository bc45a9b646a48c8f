"""``tacframe bench objects``: manifests, their draws and errors, held-out libraries, the records
and tables; and the sweep's draw of the method's initial q."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tacframe.bench_sweep import SWEEP_RANGES, sweep_overrides, tilted
from tacframe.bench_objects import episode_draw, read_manifest
from tacframe.bench_tables import objects_summary
from tacframe.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = ROOT / "examples" / "bench" / "objects-pybullet-data.yaml"


def test_the_shipped_manifest_lists_its_libraries_with_their_draws():
    pytest.importorskip("pybullet_data", reason="the manifest's root is the pybullet package")
    m = read_manifest(str(MANIFEST))
    assert [len(m[n]["objects"]) for n in ("named", "random_urdfs_dev", "random_urdfs_heldout")] \
        == [6, 500, 500]
    assert m["random_urdfs_heldout"]["held_out"] and not m["random_urdfs_dev"]["held_out"]
    label, path, draw = m["random_urdfs_heldout"]["objects"][0]
    assert label == "random_urdfs/500/500.urdf" and Path(path).is_file()
    assert draw == {"length_mm": (60.0, 220.0), "mass_kg": (0.03, 0.4)}



def test_the_study_manifest_is_the_first_hundred_development_objects_as_drawn_there():
    """Run alone, each library's objects are numbered from 0, so the same draws come out."""
    pytest.importorskip("pybullet_data", reason="the manifest's root is the pybullet package")
    full = read_manifest(str(MANIFEST))["random_urdfs_dev"]["objects"][:100]
    study = read_manifest(str(MANIFEST.parent / "objects-pybullet-data-dev100.yaml"))
    (name, lib), = study.items()
    assert not lib["held_out"] and lib["objects"] == full

def test_a_shipped_manifest_is_found_by_name_from_any_folder(tmp_path, monkeypatch):
    from tacframe.bench_objects import manifest_path, shipped_manifests
    from tacframe.errors import UsageError
    monkeypatch.chdir(tmp_path)
    assert shipped_manifests() == ["objects-pybullet-data", "objects-pybullet-data-dev100"]
    assert Path(manifest_path("objects-pybullet-data")).resolve() == MANIFEST.resolve()
    assert Path(manifest_path("objects-pybullet-data.yaml")).resolve() == MANIFEST.resolve()
    (tmp_path / "mine.yaml").write_text("libraries: {}\n")
    assert manifest_path("mine.yaml") == "mine.yaml"           # a file of the user's wins
    with pytest.raises(UsageError, match="no such file, elsewhere/objects-pybullet-data.yaml; "
                                         "the manifests tacframe ships, by name: "
                                         "objects-pybullet-data, objects-pybullet-data-dev100"):
        manifest_path("elsewhere/objects-pybullet-data.yaml")


def test_a_draw_depends_on_the_seed_and_object_and_stays_in_its_range():
    draw = {"length_mm": (60.0, 220.0), "mass_kg": (0.03, 0.4)}
    a, b = episode_draw(1, 7, draw), episode_draw(1, 7, draw)
    assert a == b and a != episode_draw(2, 7, draw) and a != episode_draw(1, 8, draw)
    for i in range(50):
        d = episode_draw(1, i, draw)
        assert 60 <= d["length_mm"] <= 220 and 0.03 <= d["mass_kg"] <= 0.4


@pytest.mark.parametrize("body, key, message", [
    ("libraries: {a: {objects: [x.urdf]}}\nroot: .\ndraw: {length: [1, 2]}\n", "draw.length",
     "did you mean 'length_mm'"),
    ("libraries: {a: {objects: [missing.urdf]}}\n", "libraries.a", "no URDF file at"),
    ("libraries: {a: {objects: [x.urdf]}}\ndraw: {mass_kg: [0.4, 0.1]}\n", "draw.mass_kg",
     "LO <= HI"),
    ("libraries: {a: {range: {pattern: 'x{}.urdf', first: 0}}}\n", "libraries.a.range",
     "expected {pattern, first, last}"),
    ("librarys: {}\n", "librarys", "did you mean 'libraries'"),
])
def test_a_bad_manifest_names_the_file_and_key(tmp_path, body, key, message):
    (tmp_path / "x.urdf").write_text("<robot name='x'/>")
    f = tmp_path / "m.yaml"
    f.write_text(body)
    with pytest.raises(ConfigError, match=message) as err:
        read_manifest(str(f))
    assert err.value.key == key and err.value.file == str(f)


def test_a_bad_manifest_exits_2_on_the_command_line(tmp_path):
    f = tmp_path / "m.yaml"
    f.write_text("libraries: {a: {objects: [nowhere.urdf]}}\n")
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "objects", "--manifest",
                        str(f), "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and f"{f}:1: libraries.a" in r.stderr, r.stderr


def test_an_engine_no_plugin_provides_exits_2_naming_the_installed_ones(tmp_path):
    (tmp_path / "x.urdf").write_text("<robot name='x'/>")
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "objects",
                        str(tmp_path / "x.urdf"), "--engine", "pybulet", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no engine named 'pybulet' (did you mean 'pybullet'?); " \
        "installed engines: " in r.stderr, r.stderr


def _record(lib, obj, scenario, outcome, held=False, reason=""):
    return {"library": lib, "object": obj, "scenario": scenario, "seed": 1, "group": "CG",
            "outcome": outcome, "held": held, "reason": reason, "failure_modes": ["SL"]}


def test_the_tables_count_success_held_and_refused_per_library():
    records = ([_record("dev", f"o{i}", "air", "success", held=i < 6) for i in range(8)]
               + [_record("dev", "o8", "air", "refused", reason="refused, too heavy"),
                  _record("dev", "o9", "air", "slipped", reason="dropped: it slid")])
    text = objects_summary(records)
    assert "| dev | air | 10 | 8/10 = 80.0 % [49.0, 94.3] | 6/10 = 60.0 % [31.3, 83.2] | " \
           "1/10 = 10.0 % [1.8, 40.4] | 0 | 0 | 0 | 0 / 1 / 0 |" in text
    assert "| dev | air | 9 | 8/9 = 88.9 %" in text                  # of those not refused
    assert "| o8 | air | 0/1 | 0/1 | refused 1 | refused, too heavy |" in text


def test_the_tables_say_how_many_stalls_end_off_the_pivot_axis_and_what_that_leaves():
    """Of 10 episodes, 1 refused, 4 stalls of which 3 end off the pivot axis: whatever turned the
    objects about the pivot axis, at most 6 of the 10 could succeed."""
    def stall(obj, off):
        return dict(_record("dev", obj, "contact", "stopped", reason="less than 1.0°"),
                    failure_modes=["ST"], phases=[{"off_axis_miss": off}])
    records = ([_record("dev", f"s{i}", "contact", "success", held=True) for i in range(4)]
               + [stall(f"t{i}", off=i < 3) for i in range(4)]
               + [_record("dev", "r", "contact", "refused", reason="refused, too wide"),
                  _record("dev", "l", "contact", "slipped", reason="dropped: it slid")])
    text = objects_summary(records)
    assert "| dev | contact | 4 | 3 | 6/10 = 60.0 % [31.3, 83.2] |" in text


def test_the_tables_count_every_abort_by_its_kind():
    """A row's counts sum to its episodes: a failed grasp, an object whose file does not load
    (a config error, exit 2) and a fault (exit 3) each have a column."""
    records = [_record("dev", "a", "air", "success", held=True),
               dict(_record("dev", "b", "air", "aborted", reason="grasp failed: ..."),
                    exit_code=3),
               dict(_record("dev", "c", "air", "aborted", reason="c.obj: vertices that are not "
                                                                 "numbers"), exit_code=2),
               dict(_record("dev", "d", "air", "aborted", reason="DriverError: ..."),
                    exit_code=3)]
    text = objects_summary(records)
    assert "| 0/4 = 0.0 % [0.0, 49.0] | 1 | 1 | 1 | 0 / 0 / 0 |" in text
    assert "| dev | air | 3 | 1/3 = 33.3 %" in text     # attempted: not the one not loaded


def test_an_object_whose_file_does_not_load_is_its_record(tmp_path):
    """A URDF neither engine can build (a movable joint): the object bench records it, not
    loaded, with the reason, where any other config error stops the bench."""
    from tacframe.bench import run_episode
    from tacframe.errors import ConfigError
    path = tmp_path / "hinge.urdf"
    path.write_text("<robot name='h'><link name='a'/><link name='b'/><joint name='j' "
                    "type='continuous'><parent link='a'/><child link='b'/></joint></robot>")
    job = {"config": "examples/sim-air.yaml", "object": str(path), "group": "CG",
           "scenario": "air", "seed": 1, "set": [], "label": "hinge.urdf", "library": "lib"}
    record = run_episode(job)
    assert record["outcome"] == "aborted" and record["exit_code"] == 2
    assert "joint 'j' is continuous; an object to reorient must be rigid" in record["reason"]
    assert record["object"] == "hinge.urdf" and record["library"] == "lib"
    with pytest.raises(ConfigError) as err:
        run_episode(dict(job, object="glue_bottle", set=["task.budget_s=soon"]))
    assert err.value.key == "task.budget_s"


@pytest.mark.slow
def test_the_object_bench_runs_objects_and_leaves_held_out_libraries_alone(tmp_path):
    """Run in a folder of the user's, far from tacframe's examples: the bench's configs come with
    the engine's plugin."""
    pybullet_data = pytest.importorskip("pybullet_data", reason="the simulation extra")
    data = Path(pybullet_data.getDataPath())
    f = tmp_path / "m.yaml"
    f.write_text(f"root: {data}\ndraw: {{length_mm: [120, 140], mass_kg: [0.05, 0.08]}}\n"
                 "libraries:\n  dev: {objects: [jenga/jenga.urdf]}\n"
                 "  heldout: {objects: [lego/lego.urdf], held_out: true}\n")
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "tacframe", "bench", "objects", "--manifest", str(f),
                        "--scenarios", "air", "--workers", "1", "--out", str(out),
                        "--set", "task.budget_s=30"],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    records = json.loads((out / "results.json").read_text())
    assert Path(records[0]["config"]).parts[-3:] == ("tacframe_pybullet", "configs", "air.yaml")
    assert [(x["library"], x["object"], x["scenario"]) for x in records] == \
        [("dev", "jenga/jenga.urdf", "air")]
    rec = records[0]
    for key in ("outcome", "held", "reason", "final_error_deg", "max_slip_mm", "final_rate_deg_s"):
        assert key in rec
    assert 120 <= rec["draw"]["length_mm"] <= 140
    assert rec["set"] == ["task.budget_s=30"]       # what reproduces it
    grasp = rec["grasp"]                            # the plan the world took, mm and degrees
    assert 0.0 <= grasp["axis_tilt_deg"] < 90.0 and 0.0 < grasp["width_mm"] < 110.0
    assert len(grasp["centre_mm"]) == 3 and grasp["moved_mm"] >= 0.0
    tables = (out / "tables.md").read_text()
    assert "| dev | air | 1 |" in tables
    first = tables.splitlines()[0]      # the provenance: version, command, machine, libraries
    assert first.startswith("tacframe ") and "`tacframe bench objects --manifest" in first
    assert "numpy " in first and "pybullet " in first and " cores, Python 3." in first


def test_the_sweep_draws_the_initial_q_only_when_asked():
    obj, v, sets = sweep_overrides(3, 1, SWEEP_RANGES)
    assert not any(s.startswith(("task.n_task_initial", "task.n_coor_initial_deg")) for s in sets)
    ranges = dict(SWEEP_RANGES, n_task_tilt_deg=(10.0, 30.0), n_coor_theta2_deg=(-0.5, 0.5))
    obj2, v2, sets2 = sweep_overrides(3, 1, ranges)
    assert obj2 == obj and all(v2[k] == v[k] for k in list(SWEEP_RANGES)[:9])  # earlier draws kept
    n = np.array(eval(next(s for s in sets2 if s.startswith("task.n_task_initial")).split("=")[1]))
    angle = math.degrees(math.acos(float(n @ [0, 0, -1])))
    assert np.linalg.norm(n) == pytest.approx(1.0) and angle == pytest.approx(v2["n_task_tilt_deg"])
    coor = eval(next(s for s in sets2 if s.startswith("task.n_coor_initial_deg")).split("=")[1])
    assert coor == [0.0, v2["n_coor_theta2_deg"], 0.0] and -0.5 <= coor[1] <= 0.5


def test_tilted_turns_an_axis_by_the_angle_toward_the_azimuth():
    for az in (0.0, 90.0, 200.0):
        d = np.array(tilted([0, 0, -1], 25.0, az))
        assert math.degrees(math.acos(float(d @ [0, 0, -1]))) == pytest.approx(25.0)
    assert not np.allclose(tilted([0, 0, -1], 25, 0), tilted([0, 0, -1], 25, 90))
