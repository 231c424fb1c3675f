"""`repro COMMAND --help`, `repro describe`, `--cfg job` and completion (repro.cli_help)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT, run_cli
from repro import cli_help
from repro import cli_completion as completion
from repro.cli_completion import COMMANDS as COMMAND_LIST
from repro.features import FEATURE_KINDS
from repro.model.em import COVARIANCE_TYPES


@pytest.fixture
def conf_copy(tmp_path):
    """A copy of conf/ in a temporary project: its help cache lives there too."""
    conf = tmp_path / "conf"
    shutil.copytree(ROOT / "conf", conf)
    return conf


def test_run_help_lists_every_group_option_with_the_schema_description(conf_copy):
    text = cli_help.command_help("run", conf_copy, summary="the experiment")
    for group, options in cli_help.group_options(conf_copy).items():
        if group in ("hydra",):
            continue
        for option in options:
            assert f" {option} " in text or f"*{option} " in text or text.rstrip().endswith(option), option
    assert "*variance" in text and " std " in text  # default marked, alternatives listed
    assert "Per-landmark features of a clip and their normalisation" in text  # FeatureConfig's docstring
    assert "MetricsConfig(" not in text  # an undocumented dataclass's signature is not a description


def test_help_is_cached_and_rebuilt_when_a_config_file_changes(conf_copy):
    env = {"REPRO_CONF_DIR": str(conf_copy)}
    first = run_cli("run", "--help", env=env)
    assert first.returncode == 0 and "sum_log_prob" in first.stdout
    # the cached path never imports the schemas (which import scikit-learn)
    probe = subprocess.run(
        [sys.executable, "-c", "import sys; from repro.cli import main; main(['run', '--help']); "
         "print('LOADED' if 'repro.config' in sys.modules or 'hydra' in sys.modules else 'LIGHT')"],
        env={**os.environ, **env}, capture_output=True, text=True, timeout=120,
    )
    assert probe.stdout.rstrip().endswith("LIGHT"), probe.stdout[-200:] + probe.stderr
    (conf_copy / "voting" / "weighted.yaml").write_text("# A new voting rule for this test.\nrule: majority\n")
    second = run_cli("run", "--help", env=env)
    assert "weighted" in second.stdout and "A new voting rule for this test." in second.stdout


def test_describe_shows_types_defaults_and_allowed_values():
    text = cli_help.describe("model")
    assert f"one of: {', '.join(COVARIANCE_TYPES)}" in text
    assert "model.covariance_type : choice = 'full'" in text
    assert "model.n_components : int or null = None" in text
    features = cli_help.describe("features")
    assert all(kind in features for kind in FEATURE_KINDS)


def test_describe_unknown_group_is_one_line_exit_2():
    proc = run_cli("describe", "modle")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "'modle' is not a config group" in proc.stderr


def test_cfg_job_leaves_out_the_sections_the_run_does_not_use():
    default = run_cli("run", "--cfg", "job")
    assert default.returncode == 0
    assert "\nrobot:" not in default.stdout and "\nvideo:" not in default.stdout
    assert "\nmodel:" in default.stdout and "not used by this run" in default.stdout
    robot = run_cli("run", "robot.enabled=true", "--cfg", "job")
    assert "\nrobot:" in robot.stdout and "\nvideo:" not in robot.stdout
    everything = run_cli("run", "--cfg", "job", "--all-groups")
    assert "\nrobot:" in everything.stdout and "\nvideo:" in everything.stdout


def test_cfg_job_with_a_typo_is_one_line_exit_2():
    proc = run_cli("run", "model.covarance_type=full", "--cfg", "job")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "covarance_type" in proc.stderr


class _Cfg:  # unused_sections reads attributes only: a DictConfig or a dataclass
    def __init__(self, source, probe, robot):
        self.data = type("D", (), {"source": source})()
        self.video = type("V", (), {"detection_probe": probe})()
        self.robot = type("R", (), {"enabled": robot})()


@pytest.mark.parametrize("source, probe, robot, unused", [
    ("synthetic", False, False, ("video", "robot")),
    ("video", False, False, ("robot",)),
    ("synthetic", True, True, ()),
])
def test_unused_sections(source, probe, robot, unused):
    assert cli_help.unused_sections(_Cfg(source, probe, robot)) == unused


def test_completion_of_commands_groups_options_and_enum_values(conf_copy):
    assert completion.complete("repro ru", conf_copy, COMMAND_LIST) == ["run"]
    assert completion.complete("repro run voting=", conf_copy, COMMAND_LIST) == ["voting=majority", "voting=sum_log_prob"]
    assert completion.complete("repro run model.covariance_type=d", conf_copy, COMMAND_LIST) == ["model.covariance_type=diag"]
    assert "model.covariance_type=" in completion.complete("repro run model.cov", conf_copy, COMMAND_LIST)
    assert completion.complete("repro describe mod", conf_copy, COMMAND_LIST) == ["model"]


def test_completion_hook_answers_bash(conf_copy):
    script = run_cli("completion", "bash").stdout
    assert script.startswith("complete ") and script.rstrip().endswith(" repro")
    # what bash runs for `complete -C`: the hook with COMP_LINE set
    hook = script.split("-C '")[1].split("'")[0].split()
    proc = subprocess.run(hook + ["repro", "vot", "run"], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "COMP_LINE": "repro run vot", "REPRO_CONF_DIR": str(conf_copy)})
    assert sorted(proc.stdout.split()) == ["voting.rule=", "voting="]
    assert run_cli("completion", "fish").returncode == 2
