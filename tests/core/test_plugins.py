"""Plugin discovery through real entry points, isolation of broken plugins, the registry."""
import importlib
import json

import pytest

from tacframe.errors import PluginError, UnknownDriver
from tacframe.plugins import PluginManager
from tests.core.conftest import make_dist

GOOD = """
import tacframe
TACFRAME_PLUGIN_API = 1
class S:
    def __init__(self, p, ctx): pass
@tacframe.hookimpl
def tacframe_drivers():
    return [tacframe.DriverSpec("tactile", "goodsensor", S)]
"""


def _manager(tmp_path, monkeypatch, *dists):
    for name, src, ep in dists:
        make_dist(tmp_path / name, name, src, ep)
        monkeypatch.syspath_prepend(str(tmp_path / name))
    importlib.invalidate_caches()
    m = PluginManager()
    m.load_entry_points()
    return m


def test_discovered_from_a_real_entry_point(tmp_path, monkeypatch):
    m = _manager(tmp_path, monkeypatch, ("goodplug", GOOD, "good = goodplug_mod"))
    info = m.info("good")
    assert info.status == "ok" and info.distribution == "goodplug" and info.version == "0.0.1"
    assert info.drivers == [("tactile", "goodsensor")]
    assert m.registry.get("tactile", "goodsensor").plugin == "good"


def test_a_plugin_that_fails_to_import_is_isolated(tmp_path, monkeypatch):
    m = _manager(tmp_path, monkeypatch,
                 ("badplug", "raise ImportError('no module named vendor_sdk')\n", "bad = badplug_mod"),
                 ("goodplug", GOOD, "good = goodplug_mod"))
    bad = m.info("bad")
    assert bad.status == "broken" and "vendor_sdk" in bad.error and "ImportError" in bad.error
    assert m.info("good").status == "ok"
    assert "goodsensor" in m.registry.names("tactile")


def test_api_mismatch_names_the_plugin(tmp_path, monkeypatch):
    src = GOOD.replace("TACFRAME_PLUGIN_API = 1", "TACFRAME_PLUGIN_API = 99")
    m = _manager(tmp_path, monkeypatch, ("oldplug", src, "old = oldplug_mod"))
    info = m.info("old")
    assert info.status == "broken"
    assert "'old'" in info.error and "oldplug" in info.error and "99" in info.error
    assert "goodsensor" not in m.registry.names("tactile")


def test_a_plugin_without_api_declaration_is_broken(tmp_path, monkeypatch):
    src = GOOD.replace("TACFRAME_PLUGIN_API = 1", "")
    m = _manager(tmp_path, monkeypatch, ("noapi", src, "noapi = noapi_mod"))
    assert "does not declare TACFRAME_PLUGIN_API" in m.info("noapi").error


def test_a_hook_with_a_wrong_signature_is_rejected(tmp_path, monkeypatch):
    src = GOOD.replace("def tacframe_drivers():", "def tacframe_drivers(registry, extra):")
    m = _manager(tmp_path, monkeypatch, ("sigplug", src, "sig = sigplug_mod"))
    info = m.info("sig")
    assert info.status == "broken" and "tacframe_drivers" in info.error


def test_a_hook_that_raises_is_isolated(tmp_path, monkeypatch):
    src = GOOD.replace('return [tacframe.DriverSpec("tactile", "goodsensor", S)]',
                       'raise ValueError("boom in registration")')
    m = _manager(tmp_path, monkeypatch, ("raiser", src, "raiser = raiser_mod"))
    assert "boom in registration" in m.info("raiser").error
    assert m.pm.get_plugin("raiser") is None


def test_two_plugins_claiming_one_driver(tmp_path, monkeypatch):
    m = _manager(tmp_path, monkeypatch, ("goodplug", GOOD, "a_good = goodplug_mod"),
                 ("twin", GOOD, "b_twin = twin_mod"))
    assert m.info("a_good").status == "ok"
    twin = m.info("b_twin")
    assert twin.status == "broken" and "already provides" in twin.error


CHECKED = """
import tacframe
from tacframe.errors import ConfigError
TACFRAME_PLUGIN_API = 1
class S:
    def __init__(self, p, ctx): pass
def _check(p):
    if p["low_mm"] >= p["high_mm"]:
        raise ConfigError("must lie below high_mm", key="tactile.left.low_mm")
@tacframe.hookimpl
def tacframe_drivers():
    return [tacframe.DriverSpec("tactile", "ranged", S, (tacframe.Param("low_mm", float, 0.0),
                                tacframe.Param("high_mm", float, 1.0)), check=_check)]
"""


ENGINE = """
import tacframe
TACFRAME_PLUGIN_API = 1
TACFRAME_REQUIRES = {REQUIRES}
@tacframe.hookimpl
def tacframe_engines():
    return [tacframe.EngineSpec("toyengine", {"air": "/air.yaml", "contact": "/contact.yaml"})]
"""


def test_an_engine_a_plugin_provides_is_found_by_name(tmp_path, monkeypatch):
    from tacframe.errors import UsageError
    m = _manager(tmp_path, monkeypatch,
                 ("engplug", ENGINE.replace("{REQUIRES}", "{}"), "eng = engplug_mod"))
    spec = m.registry.engine("toyengine")
    assert spec.plugin == "eng" and spec.configs["contact"] == "/contact.yaml"
    assert m.info("eng").engines == ["toyengine"]
    with pytest.raises(UsageError, match=r"no engine named 'toyengin' \(did you mean "
                                         r"'toyengine'\?\); installed engines: "):
        m.registry.engine("toyengin")


def test_an_engine_whose_extra_is_missing_says_what_to_install(tmp_path, monkeypatch):
    from tacframe.errors import UsageError
    src = ENGINE.replace("{REQUIRES}", "{'no_such_engine_xyz': 'tacframe[toy]'}")
    m = _manager(tmp_path, monkeypatch, ("engextra", src, "eng = engextra_mod"))
    assert m.info("eng").status == "not installed" and m.info("eng").engines == ["toyengine"]
    with pytest.raises(UsageError, match=r"engine 'toyengine' is in plugin 'eng', which is not "
                                         r"installed: .*tacframe\[toy\]"):
        m.registry.engine("toyengine")


def test_two_plugins_claiming_one_engine(tmp_path, monkeypatch):
    src = ENGINE.replace("{REQUIRES}", "{}")
    m = _manager(tmp_path, monkeypatch, ("engone", src, "a_eng = engone_mod"),
                 ("engtwin", src, "b_twin = engtwin_mod"))
    assert m.info("a_eng").status == "ok"
    twin = m.info("b_twin")
    assert twin.status == "broken" and "engine 'toyengine'" in twin.error
    assert m.registry.engine("toyengine").plugin == "a_eng"


def test_a_drivers_check_of_keys_together_runs_with_the_config(tmp_path, monkeypatch):
    from tacframe import config
    from tacframe.errors import ConfigError
    m = _manager(tmp_path, monkeypatch, ("rangeplug", CHECKED, "ranged = rangeplug_mod"))
    assert m.registry.get("tactile", "ranged").check is not None     # kept through loading
    cfg = tmp_path / "c.yaml"
    cfg.write_text("tactile:\n  left: {driver: ranged, low_mm: 0.5, high_mm: 2.0, "
                   "R_HC: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n")
    assert config.load(cfg, m.registry).of_kind("tactile")[0].params["low_mm"] == 0.5
    with pytest.raises(ConfigError, match="must lie below high_mm") as e:
        config.load(cfg, m.registry, ["tactile.left.high_mm=0.2"])
    assert e.value.key == "tactile.left.low_mm"


def test_unknown_driver_lists_known_names_and_suggests(tmp_path, monkeypatch):
    m = _manager(tmp_path, monkeypatch, ("goodplug", GOOD, "good = goodplug_mod"))
    with pytest.raises(UnknownDriver) as e:
        m.registry.get("tactile", "goodsenor")
    msg = str(e.value)
    assert "did you mean 'goodsensor'" in msg and "known tactile drivers" in msg


def test_a_driver_of_an_unknown_kind_is_refused():
    import tacframe
    with pytest.raises(PluginError, match="kind"):
        tacframe.DriverSpec("sensor", "x", lambda p, c: None)


def test_plugins_command_json_shape(run_cli):
    r = run_cli("plugins", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    names = {p["name"]: p for p in data["plugins"]}
    assert "pybullet" in names and "testrig" in names
    for p in data["plugins"]:
        assert set(p) == {"name", "distribution", "version", "status", "error", "drivers",
                          "engines"}
    assert {"kind": "gripper", "name": "ideal"} in names["testrig"]["drivers"]
    assert names["pybullet"]["engines"] == ["pybullet"] and names["testrig"]["engines"] == []


def test_plugins_command_shows_a_broken_plugin(tmp_path, run_cli, testrig_path):
    make_dist(testrig_path, "brokenplug", "import no_such_module_xyz\n", "broken = brokenplug_mod")
    r = run_cli("plugins")
    assert r.returncode == 0
    assert "broken" in r.stdout and "no_such_module_xyz" in r.stdout
    assert "testrig" in r.stdout
