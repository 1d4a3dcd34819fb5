"""The `motionscribe` command: one entry point over the package's module commands.

    cd export && uv run motionscribe --help
    uv run motionscribe train vq --config configs/vq_conv2d.json      # = python -m motionscribe.train.vq ...
    uv run motionscribe eval generation --out results/generation.json

Everything after the command words goes to that module's own command line unchanged, so
`motionscribe train ar --help` shows the AR trainer's options. Modules are imported only when run.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# command -> (module, one-line help), or -> {subcommand: (module, help)}
COMMANDS: dict = {
    "build": ("motionscribe.data.build", "build the dataset from the source archive"),
    "train": {
        "vq": ("motionscribe.train.vq", "train a motion tokenizer"),
        "ar": ("motionscribe.train.ar", "train the autoregressive generator"),
        "masked": ("motionscribe.train.masked", "train the masked generator"),
        "length": ("motionscribe.train.length", "train the length estimator"),
        "tokens": ("motionscribe.train.tokens", "encode a tokenizer's token cache"),
        "textcache": ("motionscribe.train.textcache", "build the MiniLM text caches"),
    },
    "eval": {
        "generation": ("motionscribe.eval.generation", "generation table (R-precision, FID, ...)"),
        "generation-tables": ("motionscribe.eval.generation_tables", "markdown tables of a generation results file"),
        "sweep": ("motionscribe.eval.sweep", "sampling-settings sweep on the validation split"),
        "reconstruction": ("motionscribe.eval.reconstruction", "tokenizer reconstruction table"),
        "reconstruction-tables": ("motionscribe.eval.reconstruction_tables", "markdown tables of reconstruction results"),
        "sanity": ("motionscribe.eval.sanity", "evaluator sanity rows"),
        "fit": ("motionscribe.eval.fit", "generator fit report (train pieces against val)"),
        "durations": ("motionscribe.eval.durations", "auto-duration seconds of a shipped bundle's generators"),
        "editing": ("motionscribe.eval.editing", "editing, chaining and composing measured (locality, seams, content)"),
        "understanding": ("motionscribe.eval.understanding", "'Understood as' file of a bundle, its out-of-domain threshold"),
        "free-text": ("motionscribe.eval.free_text", "both paraphrase sets, style from the prompt, broken skeletons"),
        "free-text-tables": ("motionscribe.eval.free_text_tables", "free-text tables and the app's example prompts"),
        "train-evaluator": ("motionscribe.eval.train_evaluator", "train the evaluator (motion/text embeddings)"),
        "tables": ("motionscribe.eval.tables", "markdown tables from results files"),
        "mpjpe-golden": ("motionscribe.eval.mpjpe_golden", "golden MPJPE for the web app"),
    },
    "bundle": ("motionscribe.bundle", "build a model bundle from checkpoints"),
}


def parser() -> argparse.ArgumentParser:
    """Knows only the command words (for --help and errors); the module parses the rest."""
    p = argparse.ArgumentParser(prog="motionscribe", description=__doc__.split("\n")[0])
    commands = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, target in COMMANDS.items():
        if isinstance(target, tuple):
            commands.add_parser(name, help=target[1], add_help=False)
            continue
        group = commands.add_parser(name, help=f"{name} commands: {', '.join(target)}")
        subcommands = group.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
        for sub, (_, text) in target.items():
            subcommands.add_parser(sub, help=text, add_help=False)
    return p


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    words = 2 if argv and isinstance(COMMANDS.get(argv[0]), dict) else 1
    parser().parse_args(argv[:words])    # prints help or the unknown-command error, and exits
    target = COMMANDS[argv[0]]
    module, _ = target[argv[1]] if words == 2 else target
    saved = sys.argv
    # Some mains take argv, some read sys.argv: setting it serves both and names the command in --help.
    sys.argv = [" ".join(["motionscribe", *argv[:words]]), *argv[words:]]
    try:
        importlib.import_module(module).main()
    finally:
        sys.argv = saved


if __name__ == "__main__":
    main()
