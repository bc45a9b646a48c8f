"""The docs stay true to the tool: every concrete command the README and docs/ show parses with
the CLI, every page and example they point to exists, the README stays an entrance, and no text
in the tree tells the development's history (that is CHANGELOG.md's)."""
import re
import shlex
from pathlib import Path

import pytest

from tacframe.cli import build_parser
from tacframe.plugins import default_manager

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# A usage synopsis (CONFIG, [--seeds N], K=V, ...) is not a command to run.
_PLACEHOLDER = re.compile(r"\b(?:CONFIG|PATH|N|W|K|KEY|VALUE|ADDRESS|DIR|FILE|VIEWS|OUT|NAME|"
                          r"LO|HI|FIG|HEAD_IP|PORT|ACTION|BENCH|SN)\b|\[|\.\.\.|<")


def _commands(text: str) -> list[str]:
    found = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S):
        found += [line.strip() for line in block.splitlines()]
    # Inline code is a command when it has an option or two words after `tacframe`;
    # `tacframe plot` alone is prose.
    found += [c for c in re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
              if " --" in c or len(c.split()) >= 3]
    out = []
    for line in found:
        line = re.sub(r"^(?:\.venv/bin/|\$ )", "", line.split("  #")[0].split(" # ")[0].strip())
        line = line.rstrip("&").strip()
        if line.startswith("tacframe ") and not _PLACEHOLDER.search(line[len("tacframe "):]):
            out.append(line)
    return out


COMMANDS = sorted({(p.name, c) for p in PAGES for c in _commands(p.read_text())})


def test_the_docs_show_commands_to_check():
    assert len(COMMANDS) >= 15


@pytest.mark.parametrize("page, command", COMMANDS, ids=[f"{p}: {c[:60]}" for p, c in COMMANDS])
def test_every_command_the_docs_show_parses(page, command):
    parser = build_parser(default_manager())
    try:
        args = parser.parse_args(shlex.split(command)[1:])
    except SystemExit as exc:                  # --version and --help exit 0
        assert exc.code == 0, f"{page}: `{command}` does not parse (exit {exc.code})"
        return
    assert getattr(args, "func", None) is not None, f"{page}: `{command}` names no command"


def test_the_pages_and_files_the_docs_name_exist():
    missing = []
    for page in PAGES:
        # (a path written by a command, after --out or -o, need not exist yet)
        for ref in re.findall(r"(?<![\w/.-])(?<!--out )(?<!-o )((?:docs|examples|calibration|"
                              r"benchmarks)/[\w./-]+\.(?:md|yaml|py|png))", page.read_text()):
            if not (ROOT / ref).exists():
                missing.append(f"{page.name}: {ref}")
    assert not missing, missing


def _anchor(heading: str) -> str:
    """A heading's anchor as GitHub renders it: lower case, punctuation dropped, spaces to -."""
    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


@pytest.mark.parametrize("page", [p for p in PAGES if "On this page:" in p.read_text()],
                         ids=lambda p: p.name)
def test_a_contents_list_names_every_section_in_order(page):
    text = page.read_text()
    headings = [h.strip() for h in re.findall(r"^#{2,3} (.+)$", text, flags=re.M)]
    listed = re.findall(r"^ *- \[[^\]]+\]\(#([^)]+)\)$",
                        text.split("On this page:", 1)[1].split("\n## ", 1)[0], flags=re.M)
    assert listed == [_anchor(h) for h in headings]


def test_the_readme_is_an_entrance():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    assert "make run" in text and "make test" in text


def test_no_text_in_the_tree_tells_the_development_by_numbered_session():
    pattern = re.compile(r"\bsessions? [0-9]|\bsession's\b|\bsession-[0-9]", re.I)
    here = Path(__file__).resolve()
    hits = []
    for folder in ("docs", "tacframe", "plugins", "tests", "examples", "tools", "benchmarks",
                   "calibration", "fuzz"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix in (".py", ".md", ".yaml", ".toml", ".txt") and path != here:
                for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                    if pattern.search(line):
                        hits.append(f"{path.relative_to(ROOT)}:{n}")
    for name in ("README.md", "Makefile", "pyproject.toml"):
        for n, line in enumerate((ROOT / name).read_text().splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{name}:{n}")
    assert not hits, hits


def test_every_command_line_option_says_what_it_does():
    """`--help` is the first doc a user reads: every argument of every command and subcommand,
    the plugins' included, carries a help text."""
    import argparse

    def bare(parser, path):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield from bare(sub, [*path, name])
            elif action.help is None and not isinstance(action, argparse._HelpAction):
                yield f"{' '.join(path)} {'/'.join(action.option_strings) or action.dest}"

    assert list(bare(build_parser(default_manager()), ["tacframe"])) == []
