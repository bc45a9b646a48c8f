"""Every code block of docs/plugins.md is exercised: each is a file that runs in this suite."""
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
GUIDE = (ROOT / "docs" / "plugins.md").read_text()
EXAMPLE = ROOT / "examples" / "third_party_plugin"


def blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", GUIDE, flags=re.S)


def test_every_block_is_checked():
    assert GUIDE.count("```") == 2 * (len(blocks("toml")) + len(blocks("python"))) == 6


def test_the_toml_block_is_the_example_plugins_entry_point():
    [block] = blocks("toml")
    declared = tomllib.loads(block)["project"]["entry-points"]["tacframe"]
    actual = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]["entry-points"]
    assert declared == actual["tacframe"]


def test_the_python_blocks_are_the_example_plugins_files():
    plugin, test = blocks("python")
    assert plugin == (EXAMPLE / "tacframe_flaky" / "plugin.py").read_text()
    assert test.strip() in (EXAMPLE / "tests" / "test_flaky.py").read_text()
