"""The README's commands are real: every scene file it names exists and validates, every
fdpetsc subcommand and option it shows is accepted by the parser, and its two commands are
the ones CI runs."""
import os
import re

import pytest

from fdpetsc.cli import _parser
from tests.conftest import ROOT, run_inprocess

README = open(os.path.join(ROOT, "README.md")).read()
BLOCKS = re.findall(r"```bash\n(.*?)```", README, re.S)
SCENES = sorted(set(re.findall(r"cases/[\w./-]+\.yaml", README)))


def test_the_first_block_installs_and_the_second_is_what_ci_runs():
    assert BLOCKS[0].startswith("bash .ci/install && ")
    assert BLOCKS[1].strip() == "bash .ci/test"
    with open(os.path.join(ROOT, ".ci", "run")) as f:
        assert 'exec bash "$(dirname "$0")/test"' in f.read()


@pytest.mark.parametrize("scene", SCENES)
def test_scene_named_in_readme_validates(scene):
    assert run_inprocess("check", os.path.join(ROOT, scene)) == 0


def test_subcommands_and_options_shown_exist():
    sub = _parser()._subparsers._group_actions[0].choices
    shown = 0
    for block in BLOCKS:
        for line in block.splitlines():
            for call in re.split(r"&&|;", line.split("#")[0]):
                m = re.search(r"fdpetsc (\w+)(.*)", call)
                if not m:
                    continue
                cmd, rest = m.groups()
                assert cmd in sub, cmd
                opts = {o for a in sub[cmd]._actions for o in a.option_strings}
                for opt in re.findall(r"(?<![\w-])(--[a-z][\w-]*)", rest):
                    assert opt in opts, (cmd, opt)
                shown += 1
    assert shown >= 7
