"""The README's scenario example is the reference's, and it is a valid scenario."""
import re
from pathlib import Path

from hetform_bringup.scenario import loads

ROOT = Path(__file__).resolve().parents[1]


def _first_yaml_block(path: Path) -> str:
    return re.search(r"```yaml\n(.*?)```", path.read_text(encoding="utf-8"), re.S).group(1)


def test_readme_example_is_the_reference_example_and_loads():
    readme = _first_yaml_block(ROOT / "README.md")
    assert readme == _first_yaml_block(ROOT / "docs" / "scenarios.md")
    scenario = loads(readme, source="README.md")
    assert scenario.agents and scenario.leader.path is not None


def test_readme_commands_exist():
    from hetform_bringup.cli import build_parser
    commands = set(re.findall(r"^hetform (\w+) ", (ROOT / "README.md").read_text(), re.M))
    parser = build_parser()
    known = set(parser._subparsers._group_actions[0].choices)
    assert commands and commands <= known, commands - known
