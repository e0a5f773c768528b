# learner/examples/absorbing_value.rs, on the learner checkpoints (rounds 75 and 100)
# the penalized GAIL-DAC learning runs kept (runs/compare/hopper-learn/gail-dac-i100-gp10-s*):
cargo build --release --example absorbing_value -p darl-learner
for s in 0 1 2; do for rd in 75 100; do
  target/release/examples/absorbing_value data/experts/hopper/demos.bin runs/compare/hopper-learn/gail-dac-i100-gp10-s$s/checkpoints $rd
done; done > results/diagnosis/halfcheetah-dac/gp10-hopper-gravity/absorbing_value.jsonl
