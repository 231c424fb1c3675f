"""How real a hand is: the realism statistics, their calibration search and the evidence a run records."""
