#!/usr/bin/env python3
"""Writes the README's paper-budget transfer block (tables from transfer_table.py and the
findings written for the session-7 results). Usage: python3 deploy/bench/readme_transfer.py"""
import subprocess
tables = subprocess.run(["python3", "deploy/bench/transfer_table.py"], capture_output=True, text=True, check=True).stdout.strip()
block = '''**Results under the paper's budget** (`results/transfer/<task>-<perturb>/`,
commands in `results/transfer/README.md`): every method the paper's 100
iterations of Algorithm 2 (DARL 5M env steps and 100 members, GAIL, GAIL-E and
AIRL-SO 1M), then B = 100 rounds (1M env steps) of fresh PPO (the paper: 10M,
B = 1,000); 3 seeds; the paper's values are for MuJoCo, ours for the rapier
robots. DARL's η is the paper's in Hopper (0.2) and 0.1464 in HalfCheetah (the
paper's η × transition loss kept in our state space, see the diagnosis below).

<!-- transfer-paper:begin (python3 deploy/bench/transfer_table.py) -->
''' + tables + '''
<!-- transfer-paper:end -->

What this says:

- **HalfCheetah: two seeds of three agree with the paper, the third does not.**
  With seeds 0 and 1 DARL's RC is 0.96-0.98 in both settings, the paper's 0.96,
  at or above GAIL-E's 0.94-0.96; seed 2's DARL reward is weak (RC 0.43 with
  gravity, 0.57 with dof_damping, final returns −276 and −254), as it was in the
  diagnosis (row d, 0.54), so the 3-seed means (0.78, 0.84) fall below GAIL-E's
  (0.94, 0.93). GAIL-E's fresh policy ends higher with every seed (means 3,291
  and 3,233 against DARL's 1,905 and 1,886; seeds 0-1 alone: 3,505-3,855
  against 2,755-3,191).
- **Hopper: the paper's budget makes DARL worse, and the claims fail.** DARL's
  RC is 0.62 and 0.53, below GAIL (0.71, 0.76) and far below GAIL-E (0.90,
  0.96); under equal steps (20 iterations, table below) it was 0.91 and 0.93.
  `results/diagnosis/hopper/` shows why: the 100-iteration DARL reward does not
  pay forward velocity (it pays standing as much as running, with or without the
  MI term), so fresh policies learn to stand; 60 of its 100 members (seed 0) were trained
  against a near-expert policy and rate a poor policy's states above their own
  D_learner_i. DARL's own first 20 iterations give a reward that pays velocity.
- **GAIL-E, DARL's ensemble without the MI loss and with GAIL's schedule, is the
  best learned reward in final return in all four comparisons**, and the most
  consistent in all four. On our robots the historical ensemble carries the
  transfer; DARL's additions (the MI term, g_steps = 5) did not improve on it in
  these comparisons.
- The oracle (true reward) is best except in Hopper, where GAIL-E's fresh
  policies (1,893, 2,270) beat it (1,630, 1,534) within the seeds' spread: 1M env
  steps do not converge PPO on Hopper.

'''
p = "README.md"
s = open(p).read()
if "<!-- transfer-paper:begin" in s:
    a = s.index("**Results under the paper's budget**")
    b = s.index("**Results under equal steps**")
    s = s[:a] + block + s[b:]
else:
    b = s.index("**Results under equal steps**")
    s = s[:b] + block + s[b:]
s = s.replace('''**Results under equal steps** (`results/transfer/equal-steps/`, commands in
`results/transfer/README.md`; the paper-budget comparisons are being run, see
the diagnosis below for why their DARL differs): `small` scale:''', '''**Results under equal steps** (`results/transfer/equal-steps/`, commands in
`results/transfer/README.md`), the earlier comparisons, kept as a second result: `small` scale:''')
open(p, "w").write(s)
