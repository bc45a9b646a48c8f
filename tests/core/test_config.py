"""Every config error path: the file, the line where possible, the dotted key, and a hint."""
import pytest

from tacframe import config
from tacframe.errors import ConfigError
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tests.core.conftest import RIG_YAML


def load(manager, path, overrides=(), require=("tactile", "gripper", "arm", "pose", "task")):
    return config.load(path, manager.registry, overrides, require=require,
                       task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)


def error(manager, path, overrides=(), **kw) -> ConfigError:
    with pytest.raises(ConfigError) as e:
        load(manager, path, overrides, **kw)
    return e.value


def test_the_rig_config_is_valid(manager, rig_config):
    cfg = load(manager, rig_config())
    assert set(cfg.roles) == {"world", "tactile.left", "tactile.right", "gripper", "arm", "pose"}
    assert cfg.task["phases"][0]["ablation"] == "CG"           # default
    assert cfg.task["phases"][0]["target_deg"] == 20.0         # int accepted as float
    assert cfg.roles["tactile.left"].R_HC.shape == (3, 3)
    assert cfg.host["rate_hz"] == 30.0 and cfg.safety["max_rotation_deg_per_cycle"] == 3.0


def test_missing_file(manager, tmp_path):
    e = error(manager, tmp_path / "nope.yaml")
    assert "nope.yaml" in str(e) and "no such file" in str(e)


def test_invalid_yaml_gives_the_line(manager, rig_config):
    e = error(manager, rig_config("world: {driver: clock}\ntask:\n  scenario: [air\n"))
    assert e.line is not None and e.line >= 3 and "not valid YAML" in str(e)


def test_top_level_must_be_a_mapping(manager, rig_config):
    assert "must be a mapping" in str(error(manager, rig_config("- 1\n- 2\n")))


def test_unknown_section_did_you_mean(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML + "grippr: {driver: ideal}\n"))
    assert e.key == "grippr" and "did you mean 'gripper'" in str(e)
    assert e.line == RIG_YAML.count("\n") + 1


def test_unknown_driver_key_with_line_and_hint(manager, rig_config):
    text = RIG_YAML.replace("pose: {driver: ramp, rate_deg_s: 10.0}",
                            "pose:\n  driver: ramp\n  rate_deg_sec: 10.0")
    e = error(manager, rig_config(text))
    assert e.key == "pose.rate_deg_sec" and "did you mean 'rate_deg_s'" in str(e)
    assert e.line == text.splitlines().index("  rate_deg_sec: 10.0") + 1
    assert str(e).startswith(str(e.file) + f":{e.line}: pose.rate_deg_sec")


def test_unknown_task_key(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("target_deg: 20", "target_deg: 20\n  alpha: 3")))
    assert e.key == "task.alpha" and "unknown key" in str(e)


def test_wrong_type(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("target_deg: 20", "target_deg: twenty")))
    assert e.key == "task.target_deg" and "expected float" in str(e) and "'twenty'" in str(e)


def test_out_of_range(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("target_deg: 20", "target_deg: 400")))
    assert e.key == "task.target_deg" and "above the maximum 180.0 deg" in str(e)


def test_bad_choice_with_hint(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("scenario: contact", "scenario: contakt")))
    assert e.key == "task.scenario" and "did you mean 'contact'" in str(e)


def test_bad_ablation(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML), ["task.ablation=NOPE"])
    assert e.key == "task.ablation" and "'CG', 'NTO', 'NCB', 'NC', 'NOA'" in str(e)


def test_missing_required(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("  target_deg: 20\n", "")))
    assert e.key == "task.target_deg" and "required" in str(e)


def test_missing_driver_name(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("arm: {driver: ideal}", "arm: {}")))
    assert e.key == "arm.driver" and "required" in str(e)


def test_unknown_driver_name(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("arm: {driver: ideal}", "arm: {driver: idael}")))
    assert e.key == "arm.driver" and "did you mean 'ideal'" in str(e)
    assert "known arm drivers" in str(e)


def test_section_must_be_a_mapping(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("arm: {driver: ideal}", "arm: ideal")))
    assert e.key == "arm" and "expected a mapping" in str(e)


def test_R_HC_must_be_a_rotation(manager, rig_config):
    text = RIG_YAML.replace("[[1, 0, 0], [0, 0, 1], [0, -1, 0]]", "[[1, 0, 0], [0, 2, 0], [0, 0, 1]]")
    e = error(manager, rig_config(text))
    assert e.key == "tactile.left.R_HC" and "rotation matrix" in str(e)
    e = error(manager, rig_config(RIG_YAML.replace("[[1, 0, 0], [0, 0, 1], [0, -1, 0]]", "[1, 0]")))
    assert "3 x 3" in str(e)


def test_missing_role_for_run(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML.replace("pose: {driver: ramp, rate_deg_s: 10.0}\n", "")))
    assert e.key == "pose" and "required" in str(e)


def test_a_partial_config_is_fine_for_probe(manager, rig_config):
    cfg = load(manager, rig_config("world: {driver: clock}\ntactile:\n  left: {driver: pattern, R_HC: [[1,0,0],[0,1,0],[0,0,1]]}\n"),
               require=())
    assert list(cfg.roles) == ["world", "tactile.left"]


def test_safety_errors(manager, rig_config):
    e = error(manager, rig_config(RIG_YAML), ["safety.grip_force_n=[5, 1]"])
    assert e.key == "safety.grip_force_n" and "min < max" in str(e)
    e = error(manager, rig_config(RIG_YAML), ["safety.workspace_m.min=[0, 0]"])
    assert e.key == "safety.workspace_m.min"
    e = error(manager, rig_config(RIG_YAML), ["safety.max_rotation_deg_per_cycle=45"])
    assert "above the maximum" in str(e)


def test_phases(manager, rig_config):
    text = RIG_YAML.replace("  scenario: contact\n  target_deg: 20\n",
                            "  phases:\n    - {scenario: air, target_deg: 30, name: swing}\n"
                            "    - {scenario: contact, target_deg: -10, speed_mm_s: 5}\n")
    cfg = load(manager, rig_config(text))
    p0, p1 = cfg.task["phases"]
    assert (p0["scenario"], p0["name"], p1["scenario"], p1["speed_mm_s"]) == ("air", "swing", "contact", 5.0)
    assert p1["budget_s"] == 10.0   # inherited from the task level
    e = error(manager, rig_config(text.replace("target_deg: -10", "target_dg: -10")))
    assert e.key == "task.phases.1.target_dg" and "did you mean 'target_deg'" in str(e)
    e = error(manager, rig_config(text.replace("target_deg: -10", "target_deg: -10, speed_mm_s: 5")
                                  .replace("{scenario: air, target_deg: 30, name: swing}", "{scenario: air}")))
    assert e.key == "task.phases.0.target_deg" and "required" in str(e)


def test_set_overrides_parse_yaml_scalars(manager, rig_config):
    cfg = load(manager, rig_config(), ["task.target_deg=35", "task.scenario=air",
                                       "host.rate_hz=60", "pose.rate_deg_s=1e1",
                                       "tactile.left.shear_mm=0.5",
                                       "task.n_task_initial=[0, 1, 0]"])
    ph = cfg.task["phases"][0]
    assert ph["target_deg"] == 35.0 and ph["scenario"] == "air"
    assert ph["n_task_initial"] == [0, 1, 0]
    assert cfg.host["rate_hz"] == 60.0 and cfg.roles["pose"].params["rate_deg_s"] == 10.0
    assert cfg.roles["tactile.left"].params["shear_mm"] == 0.5


def test_set_can_create_a_section_and_index_phases(manager, rig_config):
    text = RIG_YAML.replace("  scenario: contact\n  target_deg: 20\n",
                            "  phases:\n    - {scenario: air, target_deg: 30}\n")
    cfg = load(manager, rig_config(text), ["task.phases.0.target_deg=12", "safety.max_speed_m_s=0.1"])
    assert cfg.task["phases"][0]["target_deg"] == 12.0 and cfg.safety["max_speed_m_s"] == 0.1


@pytest.mark.parametrize("item, needle", [
    ("task.target_deg", "expected KEY=VALUE"),
    ("=3", "dotted names"),
    ("task..x=3", "dotted names"),
    ("task.target_deg=[1, 2", "not a YAML value"),
    ("task.phases.7.target_deg=1", "not an index"),
    ("task.target_deg.x=1", "not a mapping"),
])
def test_set_errors(manager, rig_config, item, needle):
    text = RIG_YAML.replace("  scenario: contact\n", "  scenario: contact\n  phases: [{scenario: air}]\n") \
        if "phases" in item else RIG_YAML
    e = error(manager, rig_config(text), [item])
    assert needle in str(e)


def test_set_of_an_unknown_key_is_rejected(manager, rig_config):
    e = error(manager, rig_config(), ["task.traget_deg=3"])
    assert e.key == "task.traget_deg" and "did you mean 'target_deg'" in str(e)


def test_an_error_in_a_set_value_is_located_at_the_set_not_at_a_line(manager, rig_config):
    path = rig_config()
    e = error(manager, path, ["host.rate_hz=60", "task.target_deg=[1]"])
    assert e.line is None and str(e).startswith(f"{path} (--set task.target_deg=[1]): "
                                                f"task.target_deg: ")
    e = error(manager, rig_config(RIG_YAML.replace("target_deg: 20", "target_deg: [1]")),
              ["host.rate_hz=60"])
    assert e.line is not None and "--set" not in str(e)      # the file's own error, its line


def test_check_exits_2_without_traceback(run_cli, rig_config):
    bad = rig_config(RIG_YAML.replace("target_deg: 20", "target_deg: [1]"))
    r = run_cli("check", bad)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and f"{bad}:" in r.stderr and "task.target_deg" in r.stderr
    r = run_cli("check", rig_config())
    assert r.returncode == 0, r.stderr


def test_run_with_a_bad_config_exits_2_without_traceback(run_cli, rig_config):
    r = run_cli("run", rig_config(), "--set", "task.scenario=sideways", "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert "Traceback" not in r.stderr and "task.scenario" in r.stderr


def test_usage_errors_exit_2(run_cli):
    assert run_cli("run").returncode == 2
    assert run_cli("frobnicate").returncode == 2
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.startswith("tacframe ")


def test_a_config_error_crosses_a_process_whole():
    """A bench's worker raises it in another process: its file, key and line travel with it."""
    import pickle
    from tacframe.errors import ObjectRefused
    for exc in (ConfigError("a mesh carries no mass", file="c.yaml", key="world.object_mass_kg",
                            line=4), ObjectRefused("refused, too wide", key="world.object")):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc)
        assert (back.file, back.key, back.line, back.detail) == (exc.file, exc.key, exc.line,
                                                                exc.detail)
