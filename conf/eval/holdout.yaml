# The paper's protocol: fit on `train`, report `test` (Table IV) and `people` (real-time test).
mode: holdout
splits: [train, test]
# Replicates: seeds `seed .. seed + n_seeds - 1` of the whole protocol in one process; claims are
# judged over their distribution (experiment=paper_tables sets 20).
n_seeds: 1
workers: 2           # processes for the replicate seeds (results do not depend on it)
