# tau_b x Delta at |KB| 26 (5 items x 5 people): how the dual track's two augmentation tests move F1,
# success and QA cost. The tuned profile's own setting is tau_b 0.8 and Delta by the paper's formula,
# floor(sqrt(26)) = 5: the reference point.
#
#   ccgdialog experiment sweep docs/examples/sweep/tau-delta-26.yaml --out results/sweep-tau-delta --backend ray
base:
  kb_sizes: "26"
  trials: 100
  batches: 5
  agents: [dual-track]
  profile: tuned
  seed: 0
grid:
  manager.tau_b: [0.3, 0.55, 0.8]
  manager.ef_threshold: [0, 2, 5]
reference: {manager.tau_b: 0.8, manager.ef_threshold: 5}
metric: f1
