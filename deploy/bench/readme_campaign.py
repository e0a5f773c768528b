#!/usr/bin/env python3
"""Copies the campaign's Table 1 (table, claims and picture), Fig. 3 (claims and picture) and
the scale check (table and picture, once it has runs) from results/transfer/table1.md, fig3.md
and scale.md (written by `darl campaign report results/transfer/campaign.toml`) into the
README block between the campaign markers.
Usage: python3 deploy/bench/readme_campaign.py"""
import os

BEGIN = "<!-- campaign-report:begin (python3 deploy/bench/readme_campaign.py) -->"
END = "<!-- campaign-report:end -->"


def part(path, start, stop=None):
    """The lines of `path` from the first line starting with `start` up to (not
    including) the first later line starting with `stop`."""
    lines = open(path).read().splitlines()
    i = next((k for k, l in enumerate(lines) if l.startswith(start)), None)
    if i is None:
        raise SystemExit(f"{path}: no line starting with {start!r} (has the report's format changed?)")
    j = next((k for k in range(i + 1, len(lines)) if stop and lines[k].startswith(stop)), len(lines))
    return "\n".join(lines[i:j]).strip()


table = part("results/transfer/table1.md", "| robot |", "The reward-learning runs")
learning = part("results/transfer/table1.md", "| robot | expert |", "Commits")
counts = part("results/transfer/fig3.md", "The paper's counts", "Commits")
# The scale check's report exists once `darl campaign report` has run with it in the file.
scale_md = "results/transfer/scale.md"
scale = part(scale_md, "| task | method |", "Report") if os.path.exists(scale_md) else ""
scale_block = ""
if len(scale.splitlines()) > 2:  # a header and its rule, then the pairs of runs
    scale_block = f"""

The scale check (`results/transfer/scale.md`): seed 0, fresh policies at B = 1,000 (the
paper's 1e7 env steps) against Table 1's B = 200 on the same reward:

{scale}

![training curves at B = 1,000 and B = 200](results/transfer/scale.png)"""
block = f"""{BEGIN}
Table 1 (`results/transfer/table1.md`): RC in gravity transfer, B = 200, ± standard
error over seeds, the paper's MuJoCo value in brackets:

{table}

![Table 1 on our robots: RC per method, the paper's value as a black tick](results/transfer/table1.png)

The learning runs' own final policies (true return in the original robot; in
parentheses as a fraction of our expert's, in brackets the paper's learned policy
as a fraction of its expert's, from its table of the AIL policies, which has no
GAIL-E):

{learning}

Fig. 3 (`results/transfer/fig3.md`, B = 100): {counts[0].lower() + counts[1:]}

![Fig. 3 on our robots](results/transfer/fig3.png){scale_block}
{END}"""
p = "README.md"
s = open(p).read()
a, b = s.find(BEGIN), s.find(END)
if a < 0 or b < a:
    raise SystemExit(f"{p}: no campaign block ({BEGIN!r} ... {END!r})")
s = s[:a] + block + s[b + len(END):]
open(p, "w").write(s)
