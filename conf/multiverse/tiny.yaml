# A test multiverse: 3 worlds x 5 seeds on tiny data (tests/test_multiverse_cli.py).
n_worlds: 3
n_seeds: 5
screen:
  enabled: false
knobs:
  - name: variability
    target: variability
    low: 0.5
    high: 1.25
  - name: train_persons
    target: splits.train_persons
    integer: true
    low: 2
    high: 4
