"""Fuzzing the `pa10` command: random and invalid arguments over every verb and sub-command.

Every case is invalid by construction (an unknown option, a value its option's type refuses, a
choice not offered, an option without its value, a required argument left out, garbage words,
or a name/path the verb checks before doing any work), so each must end with an exit status
!= 0, ONE line on stderr and no traceback (harness.judge)."""
from __future__ import annotations

import argparse
import random
import string

import pytest

from pa10_bringup.cli import VERBS, build_parser

from .harness import judge, run

SEED = 14
CASES_PER_PARSER = 24
CANDIDATE_VALUES = ["x", "", "1,5", "1.5", "-1", "0", "nan", "inf", "-inf", "1e308", "2147483647", "-2147483649",
                    "2.151", "0x10", "1e3", "ä", "garbage://", "tcp://", "host:", "host:99999", "[]", "None",
                    "0.0001", " 3", "--", "1_0"]


def leaf_parsers() -> list[tuple[list[str], argparse.ArgumentParser]]:
    """(command words, parser) of every verb and sub-command."""
    leaves = []

    def walk(words, parser):
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            leaves.append((words, parser))
        for action in subs:
            for name, child in action.choices.items():
                walk([*words, name], child)

    for verb, _, _ in VERBS:
        root = build_parser(verb)
        action = next(a for a in root._actions if isinstance(a, argparse._SubParsersAction))
        walk([verb], action.choices[verb])
    return leaves


def _options(parser):
    return [a for a in parser._actions if a.option_strings and not isinstance(a, argparse._HelpAction)]


def _positionals(parser):
    return [a for a in parser._actions if not a.option_strings]


def _refused_by_type(action, value: str) -> bool:
    if action.choices is not None:
        return value not in action.choices
    if action.type is None or action.type in (str,):
        return False
    try:
        action.type(value)
    except (argparse.ArgumentTypeError, ValueError, TypeError):
        return True
    return False


def _base(parser, placeholder: str) -> list[str]:
    """The required arguments with placeholder values (a path that is no bag, a node name)."""
    args = []
    for action in _positionals(parser):
        if action.nargs in ("?", "*"):
            continue
        args.append(placeholder)
    for action in _options(parser):
        if action.required:
            args += [action.option_strings[0], placeholder]
    return args


def generate(words, parser, rng: random.Random, placeholder: str) -> list[list[str]]:
    cases = []
    options = _options(parser)
    typed = [(a, v) for a in options if a.nargs != 0 for v in CANDIDATE_VALUES if _refused_by_type(a, v)]
    valued = [a for a in options if a.nargs != 0]
    for _ in range(CASES_PER_PARSER):
        base = _base(parser, placeholder)
        kind = rng.choice(["unknown", "typed", "typed", "novalue", "missing", "garbage"])
        if kind == "typed" and typed:
            action, value = rng.choice(typed)
            bad = [f"{action.option_strings[-1]}={value}"]
        elif kind == "novalue" and valued:
            bad = [rng.choice(valued).option_strings[-1]]
        elif kind == "missing" and base:
            cases.append([*words, *base[1:]] if rng.random() < 0.5 else [*words])
            continue
        elif kind == "garbage":  # "--zz...": never a prefix of a real option (argparse takes abbreviations)
            bad = ["--zz" + "".join(rng.choice(string.ascii_letters + "-_") for _ in range(rng.randint(1, 12)))]
            bad.append("".join(rng.choice(string.printable.strip() + "äß€") for _ in range(rng.randint(1, 20))))
        else:
            bad = ["--no-such-" + "".join(rng.choice(string.ascii_lowercase) for _ in range(6))]
        # some valid-looking flags around the bad one (never enough to start any work: `bad` stops it)
        flags = [a.option_strings[0] for a in options if a.nargs == 0 and not a.required]
        extra = rng.sample(flags, k=min(len(flags), rng.randint(0, 2)))
        position = rng.randint(0, len(base) + len(extra))
        rest = [*base, *extra]
        cases.append([*words, *rest[:position], *bad, *rest[position:]] if kind != "novalue"
                     else [*words, *rest, *bad])
    return cases


# Invalid by content, refused by the verb before any work (names, paths, numbers argparse passes).
HANDLER_CASES = [
    ["experiment", "--controller", "no_such_law", "--duration", "0.1"],
    ["experiment", "--arm", "zigzag", "--duration", "0.1"],
    ["experiment", "--platform", "earthquake", "--duration", "0.1"],
    ["experiment", "--arm-joint", "E7", "--duration", "0.1"],
    ["experiment", "--bag", "{file}/bag", "--duration", "0.1"],
    ["experiment", "--bag", "{file}", "--overwrite", "--duration", "0.1"],
    ["experiment", "--bag", "{nonbag}", "--overwrite", "--duration", "0.1"],
    ["demo", "--out", "{file}/demo", "--duration", "0.1"],
    ["campaign", "--controllers", "PD,nope", "--out", "{tmp}/c1"],
    ["campaign", "--platforms", "", "--out", "{tmp}/c2"],
    ["campaign", "--arms", "sine,", "--out", "{file}/c3", "--controllers", "PD", "--platforms", "zero",
     "--duration", "0.1"],
    ["analyze", "{nonbag}"],
    ["analyze", "{file}"],
    ["analyze", "{tmp}/no_such_bag"],
    ["analyze", "{nonbag}", "--output", "{file}/x.md"],
    ["analyze", "{nonbag}", "--plots", "{file}/plots"],
    ["bag", "info", "{file}"],
    ["bag", "info", "{nonbag}"],
    ["bag", "recover", "{nonbag}"],
    ["bag", "recover", "{file}"],
    ["bag", "render", "{nonbag}", "--out", "{tmp}/r.png"],
    ["bag", "play", "{nonbag}"],
    ["bag", "record", "{file}", "--duration", "0.1"],
    ["identify", "friction", "--out", "{tmp}/f.yaml"],
    ["identify", "friction", "--simulate", "--joints", "XX", "--out", "{tmp}/f.yaml"],
    ["identify", "friction", "{nonbag}", "--out", "{tmp}/f.yaml"],
    ["identify", "motor-inertia"],
    ["identify", "check"],
    ["identify", "check", "--simulate", "--duration", "0.001"],
    ["identify", "check", "--simulate", "--friction", "{file}"],
    ["model-eval", "--arm", "zigzag"],
    ["model-eval", "--variants", "sideways"],
    ["report", "--out", "{file}/report", "--quick"],
    ["fidelity", "{file}"],
    ["fidelity", "{tmp}/none.csv"],
    ["fidelity", "{nonbag}"],
]


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    file = tmp / "a_file"
    file.write_text("not a bag\n")
    nonbag = tmp / "not_a_bag"
    nonbag.mkdir()
    (nonbag / "thesis.tex").write_text("keep me\n")
    return {"tmp": str(tmp), "file": str(file), "nonbag": str(nonbag)}


def test_random_invalid_arguments_over_every_verb_are_refused_in_one_line(places):
    rng = random.Random(SEED)
    verdicts = []
    for words, parser in leaf_parsers():
        for args in generate(words, parser, rng, places["nonbag"]):
            verdicts.append(judge("cli fuzz", run(args)))
    assert "FAILED" not in verdicts, [v for v in verdicts if v == "FAILED"]
    assert len(verdicts) >= 300


def test_invalid_content_is_refused_before_any_work(places):
    verdicts = []
    for case in HANDLER_CASES:
        args = [part.format(**places) for part in case]
        verdicts.append(judge("cli content", run(args)))
    # nothing of ours was deleted by an --overwrite
    assert (places["nonbag"] + "/thesis.tex") and open(places["nonbag"] + "/thesis.tex").read() == "keep me\n"
    assert open(places["file"]).read() == "not a bag\n"
    assert verdicts.count("FAILED") == 0, verdicts
