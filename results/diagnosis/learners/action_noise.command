# binary: target/release/examples/action_noise of commit 7d57fa5 (cargo build --release -p darl-learner --example action_noise)
for pair in "gail-s0:runs/compare/hopper-learn/gail-i100-s0" "gail-dm1-s0:runs/diagnosis/learners/gail-dm1-s0" "gail-ls-1.6-s0:runs/diagnosis/learners/gail-ls-1.6-s0"; do
  n=${pair%%:*}; r=${pair#*:}
  target/release/examples/action_noise data/experts/hopper/demos.bin $r/reward.ensemble 0,0.05,0.1,0.2,0.3,0.61 > results/diagnosis/learners/action_noise-$n.jsonl
done
