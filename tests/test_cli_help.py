"""`repro COMMAND --help`, `repro describe`, `--cfg job` and completion (repro.app.cli_help)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT
from repro.app import cli_help, cli_overrides
from repro.app.extensions import EXTENSIONS
from repro.app.cli import USAGE, main
from repro.app import cli_completion as completion
from repro.app.cli_completion import COMMANDS as COMMAND_LIST
from repro.features import FEATURE_KINDS
from repro.run.extensions import unused_sections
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


def _cli(capsys, *args):
    """``repro ARGS`` in this process: (exit status, stdout, stderr)."""
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_help_is_cached_and_rebuilt_when_a_config_file_changes(conf_copy, monkeypatch, capsys):
    env = {"REPRO_CONF_DIR": str(conf_copy)}
    monkeypatch.setenv("REPRO_CONF_DIR", str(conf_copy))
    code, first, _ = _cli(capsys, "run", "--help")
    assert code == 0 and "sum_log_prob" in first
    # the cached path never imports the schemas (which import scikit-learn)
    probe = subprocess.run(
        [sys.executable, "-c", "import sys; from repro.app.cli import main; main(['run', '--help']); "
         "print('LOADED' if 'repro.config' in sys.modules or 'hydra' in sys.modules else 'LIGHT')"],
        env={**os.environ, **env}, capture_output=True, text=True, timeout=120,
    )
    assert probe.stdout.rstrip().endswith("LIGHT"), probe.stdout[-200:] + probe.stderr
    (conf_copy / "voting" / "weighted.yaml").write_text("# A new voting rule for this test.\nrule: majority\n")
    _, second, _ = _cli(capsys, "run", "--help")
    assert "weighted" in second and "A new voting rule for this test." in second


def test_describe_shows_types_defaults_and_allowed_values():
    text = cli_help.describe("model")
    assert f"one of: {', '.join(COVARIANCE_TYPES)}" in text
    assert "model.covariance_type : choice = 'full'" in text
    assert "model.n_components : int or null = None" in text
    features = cli_help.describe("features")
    assert all(kind in features for kind in FEATURE_KINDS)


def test_describe_unknown_group_is_one_line_exit_2(capsys):
    code, _, err = _cli(capsys, "describe", "modle")
    assert code == 2
    assert err.count("\n") == 1 and "'modle' is not a config group" in err


def test_cfg_job_leaves_out_the_sections_the_run_does_not_use(capsys):
    code, default, _ = _cli(capsys, "run", "--cfg", "job")
    assert code == 0
    assert "\nrobot:" not in default and "\nvideo:" not in default
    assert "\nmodel:" in default and "not used by this run" in default
    _, robot, _ = _cli(capsys, "run", "robot.enabled=true", "--cfg", "job")
    assert "\nrobot:" in robot and "\nvideo:" not in robot
    _, probe, _ = _cli(capsys, "run", "video.detection_probe=clip.avi", "--cfg", "job")
    assert "\nvideo:" in probe and "\nrobot:" not in probe


def test_cfg_job_is_printed_here_unless_a_hydra_only_flag_is_given():
    assert not cli_overrides.wants_used_config(["--cfg", "job", "-m"])
    assert cli_overrides.wants_used_config(["seed=1", "--cfg", "job", "hydra.verbose=repro"])
    assert not cli_overrides.wants_used_config(["--cfg", "hydra"])


def test_cfg_job_with_a_typo_is_one_line_exit_2(capsys):
    code, _, err = _cli(capsys, "run", "model.covarance_type=full", "--cfg", "job")
    assert code == 2 and err.count("\n") == 1 and "covarance_type" in err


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
    assert unused_sections(_Cfg(source, probe, robot), EXTENSIONS) == unused
    plain = {"data": {"source": source}, "video": {"detection_probe": probe}, "robot": {"enabled": robot}}
    assert unused_sections(plain, EXTENSIONS) == unused  # a run's resolved config (its MLflow params)


def test_completion_of_commands_groups_options_and_enum_values(conf_copy):
    assert completion.complete("repro ru", conf_copy, COMMAND_LIST) == ["run"]
    assert completion.complete("repro run voting=", conf_copy, COMMAND_LIST) == ["voting=majority", "voting=sum_log_prob"]
    assert completion.complete("repro run model.covariance_type=d", conf_copy, COMMAND_LIST) == ["model.covariance_type=diag"]
    assert "model.covariance_type=" in completion.complete("repro run model.cov", conf_copy, COMMAND_LIST)
    assert completion.complete("repro describe mod", conf_copy, COMMAND_LIST) == ["model"]


def test_completion_hook_answers_bash(conf_copy, capsys):
    code, script, _ = _cli(capsys, "completion", "bash")
    assert script.startswith("complete ") and script.rstrip().endswith(" repro")
    # what bash runs for `complete -C`: the hook with COMP_LINE set
    hook = script.split("-C '")[1].split("'")[0].split()
    proc = subprocess.run(hook + ["repro", "vot", "run"], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "COMP_LINE": "repro run vot", "REPRO_CONF_DIR": str(conf_copy)})
    assert sorted(proc.stdout.split()) == ["voting.rule=", "voting="]
    assert _cli(capsys, "completion", "fish")[0] == 2


def test_help_descriptions_wrap_and_are_never_cut(conf_copy):
    """Every option's summary and every key's description appears whole (words in order, only
    the line breaks differ); no line is wider than HELP_WIDTH unless it is one unbreakable word."""
    import re

    for command in ("run", "calibrate", "generate"):
        summary = cli_help._usage_summary(USAGE, command)
        text = cli_help.command_help(command, conf_copy, summary=summary)
        flat = " ".join(text.split())
        for group, options in cli_help.group_options(conf_copy).items():
            for option in options:
                doc = cli_help.option_summary(conf_copy / group / f"{option}.yaml")
                if doc and group in cli_help.default_choices(conf_copy, cli_help.COMMAND_SCHEMAS[command][0]):
                    assert " ".join(doc.split()) in flat, (command, group, option)
        for line in text.splitlines():
            words = line.split()
            assert len(line) <= cli_help.HELP_WIDTH or (len(words) == 1 or len(line) - len(words[-1]) <= 40), line
        assert not re.search(r"\w\.\.\.$", text, re.M)  # no "...th"-style cut marks
    calibrate = cli_help._usage_summary(USAGE, "calibrate")
    assert calibrate.endswith("(calibrate.install=true: into conf/data/)")
    described = " ".join(cli_help.describe("model").split())
    for info in cli_help.field_infos(cli_help._group_schema(cli_help.schema_of("run"), "model"), prefix="model."):
        assert info.doc in described
    assert cli_help.wrap("  x ", "a " * 80, width=40)[1].startswith("    a")
    assert cli_help.wrap("> ", "averyveryverylongwordthatcannotbreak tail", width=10) == [
        "> averyveryverylongwordthatcannotbreak", "  tail"]
