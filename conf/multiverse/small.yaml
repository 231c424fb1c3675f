# The multiverse `make reproduce` runs on a 2-core machine: the paper's knobs (paper.yaml) on a
# smaller design -- 8 worlds x 10 replicate seeds. Its verdicts say the same kind of thing as the
# full design's with less resolution (fewer worlds to share verdicts over).
defaults: paper
n_worlds: 8
n_seeds: 10
