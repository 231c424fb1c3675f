# The paper's protocol: fit on `train`, report `test` (Table IV) and `people` (real-time test).
# Replicates: seeds `seed .. seed + n_seeds - 1` of the whole protocol in one process; claims are
# judged over their distribution (eval.n_seeds; experiment=paper_tables sets 20).
