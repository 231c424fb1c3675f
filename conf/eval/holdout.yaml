# The paper's protocol: fit on `train`, report `test` (Table IV) and `people` (real-time test).
mode: holdout
splits: [train, test]
