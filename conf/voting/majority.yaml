# Paper, Table II: each landmark votes for the gesture of its most responsible component; the
# video gets the gesture with most votes. Ties: the larger summed log-responsibility wins.
