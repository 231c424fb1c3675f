# The paper's multiverse: every generator knob whose value the paper does not fix, with a range a
# reader of the paper could defend, and a 160-world Sobol design (repro.multiverse; the first 160
# points of the scrambled sequence: enough worlds that >= 64 survive conditioning). Each world is
# the paper's protocol (experiment=paper_tables on the generator's defaults, data=synthetic) with
# 20 replicate seeds; worlds are accepted by how plausible they make Table III (conditioning) and
# every other claim is judged over the accepted ones. Schema: repro.config.multiverse.
n_worlds: 160
n_seeds: 20
knobs:
  - name: variability
    target: variability
    low: 0.5
    high: 1.25
    why: "the paper gives no person-to-person spread (hand size, amplitude, tempo, posture)"
  - name: difficulty
    target: difficulty
    low: 0.5
    high: 2.0
    why: "sensor noise of the paper's depth camera and detector is not reported"
  - name: amplitude
    target: persons.amplitude
    scale: true
    low: 0.7
    high: 1.3
    why: "how large the paper's subjects' motions were is not reported"
  - name: train_persons
    target: splits.train_persons
    integer: true
    low: 2
    high: 10
    why: "80 training videos, but from how many people is not stated"
  - name: finger_bone_spread
    target: persons.finger_bone_spread
    range_from: realism
    why: "per-person finger anatomy (realism-consistent range)"
  - name: palm_bone_spread
    target: persons.palm_bone_spread
    range_from: realism
    why: "per-person palm anatomy (realism-consistent range)"
  - name: ar_noise_px
    target: sensor.ar_noise_px
    range_from: realism
    why: "correlated tracker error (realism-consistent range)"
  - name: ar_coef
    target: sensor.ar_coef
    range_from: realism
    why: "memory of the tracker error (realism-consistent range)"
