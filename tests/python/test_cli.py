"""The `motionscribe` command dispatches its command words to the module mains and passes the rest on."""
import importlib.util
import sys

import pytest

from motionscribe import cli


def _modules():
    for target in cli.COMMANDS.values():
        yield from (target.values() if isinstance(target, dict) else [target])


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("build", "train", "eval", "bundle"))
    assert "vq, ar, masked, length" in out


def test_train_vq_reaches_the_tokenizer_trainers_own_command_line(capsys):
    argv = list(sys.argv)
    with pytest.raises(SystemExit) as exit_:
        cli.main(["train", "vq", "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: motionscribe train vq ") and "--config CONFIG" in out and "--max-minutes" in out
    assert sys.argv == argv, "sys.argv is restored"


def test_the_rest_of_the_command_line_goes_to_the_module(monkeypatch):
    seen = {}
    monkeypatch.setattr("motionscribe.train.ar.main", lambda: seen.setdefault("argv", list(sys.argv)))
    cli.main(["train", "ar", "--config", "configs/ar_tiny.json", "--set", "train.steps=3", "--max-minutes", "-1"])
    assert seen["argv"] == ["motionscribe train ar", "--config", "configs/ar_tiny.json", "--set", "train.steps=3",
                            "--max-minutes", "-1"]


@pytest.mark.parametrize("argv, message", [(["train", "nope"], "invalid choice: 'nope'"),
                                           (["nope"], "invalid choice: 'nope'"),
                                           (["eval"], "required: SUBCOMMAND"), ([], "required: COMMAND")])
def test_an_unknown_or_missing_command_is_an_error(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(argv)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_every_command_names_a_module_with_a_main():
    for module, _ in _modules():
        spec = importlib.util.find_spec(module)
        assert spec is not None, module
        assert "\ndef main(" in open(spec.origin).read(), module
