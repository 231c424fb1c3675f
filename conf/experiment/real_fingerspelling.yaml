# @package _global_
# EXPLORATORY, not a paper claim: the paper's method -- per-landmark variance features, K = 4
# full-covariance GMM fitted with the paper's EM, majority vote of the 21 landmarks -- on REAL
# MediaPipe hand sequences: fingerspelt letters of the spoken-to-signed lexicon (`make
# real-hands`; docs/real_hands.md), right hand, leave-one-language-out (eval=lopo, person =
# sign language: the lexicon names no signer). External validity of the method, nothing more:
# the paper's claims are about its own four gestures, so its claims table here is not evidence.
#
# Letters: J and Z, traced in the air in the manual alphabets derived from the French/American
# one (the lexicon's median wrist travel, repro.realism.statistics: J 3.54, Z 3.32 hand sizes), and A (fist)
# and B (flat hand), two held shapes as different as letters get (A 2.77, B 2.31: the clips
# include the hand's approach). The variance feature sees motion, not shape (a held pose only
# has the detector's jitter as variance), so this set asks two questions: are the moving letters
# told from the held ones, and are two held shapes told apart at all? Each of the four is signed
# once in each of 15 languages (60 clips), as often as any letter of the lexicon.
defaults:
  - override /data: pose
  - override /eval: lopo
experiment: real_fingerspelling
data:
  path: ${repro_lexicon:}
  gestures: [A, B, J, Z]
