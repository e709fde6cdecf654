"""What scripts/strict-batch-figure, strict-batch-table and strict-batch-offset-table share: the
published strict-batch curves (IQ-Learn Figure 2, N = 1 / 3 / 7 / 10 / 15, as issue 12 quotes them;
None where the issue gives no number; LunarLander's are on v2, the same dynamics with the wind off),
the number format of the READMEs and the generated-block rule (--write / --check)."""
import argparse
import os
import sys

SIZES = [1, 3, 7, 10, 15]

PUBLISHED = {
    "CartPole-v1": {"IQ-Learn χ²": [458, 485, 500, 500, 500], "EDM": [220, 450, 495, 500, 500],
                    "AVRIL": [380, 430, 410, 425, 500], "BC": [170, 300, 400, 450, 500],
                    "ValueDICE": [170, 360, 410, 470, 500]},
    "Acrobot-v1": {"IQ-Learn χ²": [-83, -75, None, None, None], "EDM": [-125, -75, None, None, None],
                   "AVRIL": [-300, -150, -95, -75, -75], "BC": [-160, -90, -75, None, None],
                   "ValueDICE": [-140, -110, -105, -75, -75]},
    "LunarLander-v3": {"IQ-Learn χ²": [127, 239, 285, 285, 285], "EDM": [0, 195, 240, 245, 250],
                       "AVRIL": [-120, 105, 200, 220, 230], "BC": [-50, 69, 243, 252, 260],
                       "ValueDICE": [-200, 135, 210, 230, 250]},
}

# (file stem of the results, env id)
ENVS = [("cartpole-v1", "CartPole-v1"), ("acrobot-v1", "Acrobot-v1"), ("lunarlander-v3", "LunarLander-v3")]


def num(x, spec=".0f"):
    """A number as the READMEs write it: U+2212 for the minus sign."""
    return format(x, spec).replace("-", "\u2212")


def block_cli(prog, doc, make_block, extra_args=()):
    """The scripts' command line: print the block, or --write FILE / --check FILE, where FILE holds
    the lines '<!-- scripts/PROG: begin (generated; do not edit) -->' and '<!-- scripts/PROG: end
    -->'. --write writes a temporary file and renames it, so an interrupted run leaves FILE as it
    was. make_block(args) returns the block's text; errors are one line naming the file."""
    begin = f"<!-- scripts/{prog}: begin (generated; do not edit) -->"
    end = f"<!-- scripts/{prog}: end -->"
    ap = argparse.ArgumentParser(prog=prog, description=doc.splitlines()[0])
    for flag, kwargs in extra_args:
        ap.add_argument(flag, **kwargs)
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--write", metavar="FILE")
    group.add_argument("--check", metavar="FILE")
    args = ap.parse_args()
    block = make_block(args)
    path = args.write or args.check
    if not path:
        sys.stdout.write(block)
        return
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        sys.exit(f"{prog}: {path}: {e.strerror}")
    if text.count(begin) != 1 or text.count(end) != 1 or text.index(begin) > text.index(end):
        sys.exit(f"{prog}: {path}: needs one line '{begin}' and then one '{end}'")
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    new = head + begin + "\n" + block + end + tail
    if args.check:
        if new != text:
            sys.exit(f"{prog}: {path}: the generated block differs from its sources; "
                     f"run scripts/{prog} --write {path}")
        return
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(new)
    os.replace(tmp, path)
